"""The recording's data entities, logged for reading back (``trailblaze inspect --export``):
one record per decision, the trunk pose at the body pose rate, and the run's events.

* ``decisions`` (AnyValues, at the decision's time): ``number`` (the decision, 1-based; not
  ``decision``, the timeline's name), ``cell`` (i, j), ``a_pi``, ``a_sigma`` (action
  indices, ``policy.mapping.actions``).
* ``world/robot/trunk`` (Transform3D columns): the trunk body's position and orientation.
* ``events`` (TextLog with a level, plus AnyValues ``kind``, ``number`` (the decision), ``body``,
  ``obstacle``, ``position``, ``detail``), at the event's time on both timelines: collisions
  (WARN), move timeouts (WARN), falls (ERROR, the text naming the cause), stuck (WARN, where
  it was declared). The viewer's ``events`` log jumps there on click.
* ``metrics/frontiers``: the frontier cell count after each scan (with the other metrics).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr

DECISIONS_ENTITY = "decisions"
TRUNK_ENTITY = "world/robot/trunk"
EVENTS_ENTITY = "events"
EVENT_LEVELS = {"collision": rr.TextLogLevel.WARN, "timeout": rr.TextLogLevel.WARN,
                "fall": rr.TextLogLevel.ERROR, "stuck": rr.TextLogLevel.WARN}
"""Event kinds and their TextLog level."""


def log_decision_record(stream: rr.RecordingStream, decision: int, cell: tuple[int, int],
                        a_pi: int, a_sigma: int) -> None:
    """One row of the decision table (a few integers)."""
    stream.log(DECISIONS_ENTITY, rr.AnyValues(
        number=np.int64(decision), cell=np.asarray(cell, dtype=np.int64),
        a_pi=np.int64(a_pi), a_sigma=np.int64(a_sigma)))


def log_event(stream: rr.RecordingStream, kind: str, text: str, decision: int, *,
              body: str = "", obstacle: str = "",
              position: Sequence[float] | None = None, detail: str = "") -> None:
    """One event as a levelled text line with its fields alongside."""
    pos = np.asarray(position if position is not None else [np.nan] * 3, dtype=np.float64)
    stream.log(EVENTS_ENTITY, rr.TextLog(text, level=EVENT_LEVELS[kind]), rr.AnyValues(
        kind=kind, number=np.int64(decision), body=body, obstacle=obstacle, position=pos,
        detail=detail))


def send_trunk(stream: rr.RecordingStream, indexes: list[rr.TimeColumn], pos: np.ndarray,
               quat_xyzw: np.ndarray) -> None:
    """The trunk's buffered poses ((T, 3) world metres, (T, 4) quaternions) as columns."""
    stream.send_columns(TRUNK_ENTITY, indexes=indexes, columns=rr.Transform3D.columns(
        translation=pos, quaternion=quat_xyzw))


MAX_STRIP_POINTS = 1000
"""Points kept in the path / trajectory strips (thinned evenly beyond this)."""


def thin(points: np.ndarray, most: int = MAX_STRIP_POINTS) -> np.ndarray:
    """At most ``most`` points of a polyline (even stride, last point kept): the strips are
    re-logged every decision, so their size must stay bounded."""
    if len(points) <= most:
        return points
    keep = np.unique(np.append(np.linspace(0, len(points) - 1, most).astype(np.int64),
                               len(points) - 1))
    return points[keep]
