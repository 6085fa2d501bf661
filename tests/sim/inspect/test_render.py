"""``trailblaze render``: a recording replayed and drawn by MuJoCo's offscreen renderer into a
real MP4 (one frame per recorded trunk pose, the replay checked against the recording)."""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from trailblaze.resources import SCENARIOS_DIR
from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.inspect.render import mismatch
from trailblaze.sim.inspect.tables import trajectory_table
from trailblaze.sim.recording.reader import read_recording, read_summary

QUICK = SCENARIOS_DIR / "quick.yaml"
ROOT = Path(__file__).resolve().parents[3]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


def _gl_works() -> bool:
    probe = "from trailblaze.sim.inspect.render import check_gl; check_gl()"
    return subprocess.run([sys.executable, "-c", probe], env=ENV, cwd=ROOT,
                          capture_output=True, timeout=120).returncode == 0


@pytest.fixture(scope="module")
def rrd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from trailblaze.sim.scenario.loading import load_scenario, override

    out = tmp_path_factory.mktemp("render") / "run.rrd"
    s = override(load_scenario(QUICK), {"explorer.name": "random", "locomotion": "planar",
                                        "seed": 2, "limits.max_decisions": 3})
    run_scenario(s, scenario_path=QUICK, rrd_path=out, handle_signals=False)
    return out


def test_render_writes_one_frame_per_trunk_pose(rrd: Path, tmp_path: Path) -> None:
    imageio = pytest.importorskip("imageio.v2", reason="the video extra (imageio) is missing")
    pytest.importorskip("imageio_ffmpeg", reason="the video extra (imageio-ffmpeg) is missing")
    if not _gl_works():
        pytest.skip(f"no offscreen OpenGL with MUJOCO_GL={ENV['MUJOCO_GL']} on this machine")
    mp4 = tmp_path / "run.mp4"
    done = subprocess.run([sys.executable, "-m", "trailblaze", "render", str(rrd), "--out",
                           str(mp4), "--size", "160x120"], env=ENV, cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "the replay matches the recording" in done.stderr
    reader = imageio.get_reader(str(mp4), format="FFMPEG")  # its len() is inf: iter_data
    frames = np.stack(list(reader.iter_data()))
    poses = len(trajectory_table(read_recording(rrd, ("world/robot/trunk",)))["x"])
    assert frames.shape == (poses, 120, 160, 3)
    assert frames[0].std() > 5  # not a blank frame
    # the camera follows the trunk: the floor moves under it, frames change
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 1


def test_mismatch_names_the_first_difference(rrd: Path) -> None:
    s = read_summary(rrd)
    assert mismatch(s, s) is None
    other = copy.deepcopy(s)
    other["coverage_at_decision"][1] += 0.01
    assert mismatch(s, other).startswith("coverage after decision 2: recorded ")
    short = copy.deepcopy(s)
    short["decisions"] -= 1
    short["coverage_at_decision"] = short["coverage_at_decision"][:-1]
    assert mismatch(s, short) == f"decisions: recorded {s['decisions']}, replayed " \
        f"{s['decisions'] - 1}"


def test_bad_input_is_one_line(rrd: Path, tmp_path: Path,
                               capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["render", str(rrd), "--out", str(tmp_path / "run.avi")]) == 2
    assert main(["render", str(tmp_path / "no.rrd"), "--out", str(tmp_path / "a.mp4")]) == 2
    assert main(["render", str(rrd), "--out", str(tmp_path / "a.mp4"), "--size", "99"]) == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(lines) == 3 and "Traceback" not in "\n".join(lines), lines
    assert "--out" in lines[0] and "no such file" in lines[1] and "--size" in lines[2]
    assert not (tmp_path / "a.mp4").exists()
