"""The null recorder takes every call of the real one and records nothing."""

from __future__ import annotations

import numpy as np

from trailblaze.sim.recording.null import NullRecorder
from trailblaze.sim.recording.writer import Recorder


def test_every_recorder_method_is_a_null_one() -> None:
    methods = [n for n, v in vars(Recorder).items()
               if callable(v) and not (n.startswith("__") and n.endswith("__"))]
    assert "log_event" in methods and "close" in methods
    for name in methods:
        assert getattr(NullRecorder, name) is not getattr(Recorder, name), name
    assert Recorder.active and not NullRecorder.active


def test_a_null_recorder_writes_nothing(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    rec = NullRecorder()
    rec.set_time(1.5, 3)
    rec.log_event("collision", "collision: trunk hit wall", position=(0.0, 0.0, 0.0))
    rec.log_metrics(coverage=0.5)
    rec.log_collisions(np.zeros((1, 3)))
    rec.log_summary({"status": "explored"})
    rec.close()
    rec.close()
    assert list(tmp_path.iterdir()) == [] and rec.path is None
