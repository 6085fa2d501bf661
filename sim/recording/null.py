"""The recorder of a run that records nothing: ``NullRecorder`` takes every ``Recorder`` call
and does nothing, so the runner and the robot platform log unconditionally instead of asking
whether there is a recording at each call.

``active`` is False on it (True on a real recorder): the one place that prepares something
costly only to log it (drawing a decision's exploration graph) asks it first.
"""

from __future__ import annotations

from trailblaze.sim.recording.writer import Recorder


class NullRecorder(Recorder):
    """A ``Recorder`` with no stream and no file; every method of ``Recorder`` does nothing."""

    active = False

    def __init__(self) -> None:  # no stream, no file
        self.path = None
        self.live = None


def _nothing(self: NullRecorder, *args: object, **kwargs: object) -> None:
    return None


for _name, _attr in list(vars(Recorder).items()):  # every method, so none can be missed
    if callable(_attr) and not (_name.startswith("__") and _name.endswith("__")):
        setattr(NullRecorder, _name, _nothing)
del _name, _attr
