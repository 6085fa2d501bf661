"""What went wrong in a run, and when: the events table of a recording (collisions, move
timeouts, falls), from its ``events`` entity, or from the summary for older recordings."""

from __future__ import annotations

import math
from typing import Any

from trailblaze.sim.recording.entities import DECISIONS_ENTITY, EVENTS_ENTITY, TRUNK_ENTITY
from trailblaze.sim.recording.reader import Recording

EVENT_COLUMNS = ("sim_time_s", "decision", "kind", "body", "obstacle", "x", "y", "z", "what")
"""Columns of ``events.csv``; ``decision``: the decision whose move it happened in (0: before
the first)."""
Table = dict[str, list[Any]]


def event_table(rec: Recording) -> tuple[Table, str]:
    """(events in time order, where they came from: "recording" or a note on what the summary
    alone can tell)."""
    if {EVENTS_ENTITY, DECISIONS_ENTITY, TRUNK_ENTITY} & set(rec.rows):  # the events log's era
        return _from_recording(rec), "recording"
    return _from_summary(rec.summary or {}), (
        "summary (recording predates the events log: collisions capped at the summary's "
        "list, no decision numbers, no timeout times)")


def _one(v: Any, default: Any = "") -> Any:
    """The single instance of a component row (rows are lists of instances)."""
    if v is None:
        return default
    return v[0] if isinstance(v, list) and len(v) == 1 else (v if v != [] else default)


def _from_recording(rec: Recording) -> Table:
    t, _ = rec.times(EVENTS_ENTITY)
    col = rec.column
    pos = col(EVENTS_ENTITY, "position")
    out: Table = {c: [] for c in EVENT_COLUMNS}
    def at(component: str, k: int) -> Any:  # a column rerun left out (all "") reads as None
        v = col(EVENTS_ENTITY, component)
        return v[k] if k < len(v) else None

    for k in range(len(t)):
        p = pos[k] if k < len(pos) and pos[k] else [math.nan] * 3
        row = {"sim_time_s": float(t[k]),
               "decision": int(_one(at("number", k), 0)),
               "kind": _one(at("kind", k)),
               "body": _one(at("body", k)),
               "obstacle": _one(at("obstacle", k)),
               "x": p[0], "y": p[1], "z": p[2],
               "what": _one(at("TextLog:text", k))}
        for c in EVENT_COLUMNS:
            out[c].append(row[c])
    return out


def _from_summary(s: dict[str, Any]) -> Table:
    out: Table = {c: [] for c in EVENT_COLUMNS}
    rows = []
    for e in s.get("collision_events", []):
        p = e.get("position_m") or [math.nan] * 3
        rows.append({"sim_time_s": e["time_s"], "decision": None, "kind": "collision",
                     "body": e["body"], "obstacle": e["obstacle"], "x": p[0], "y": p[1],
                     "z": p[2], "what": f"collision: {e['body']} hit {e['obstacle']}"})
    if s.get("status") == "fell":
        rows.append({"sim_time_s": s.get("sim_time_s"), "decision": s.get("decisions"),
                     "kind": "fall", "body": "", "obstacle": "", "x": math.nan, "y": math.nan,
                     "z": math.nan, "what": f"fell: {s.get('reason', '')}"})
    for r in rows:
        for c in EVENT_COLUMNS:
            out[c].append(r[c])
    return out


def format_events(table: Table) -> str:
    """One line per event: sim time, decision, what."""
    n = len(table["kind"])
    if not n:
        return "no events: no collision, move timeout or fall"
    lines = [f"{'sim time':>9}  {'decision':>8}  what"]
    for k in range(n):
        d = table["decision"][k]
        lines.append(f"{table['sim_time_s'][k]:>8.2f}s  {'?' if d is None else d:>8}  "
                     f"{table['what'][k]}")
    return "\n".join(lines)


def count_by_kind(table: Table) -> dict[str, int]:
    """{kind: events}."""
    out: dict[str, int] = {}
    for k in table["kind"]:
        out[k] = out.get(k, 0) + 1
    return out
