"""SIGINT / SIGTERM during a run or a sweep: readable recordings, status interrupted, resumable."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from trailblaze.resources import SCENARIOS_DIR
from trailblaze.sim.batch.sweep import field_overrides, pending, plan, result_path, run_sweep
from trailblaze.sim.recording.writer import read_summary

ROOT = Path(__file__).resolve().parents[3]
QUICK = SCENARIOS_DIR / "quick.yaml"
RERUN = Path(sys.executable).parent / "rerun"


def _long(tmp_path: Path, name: str = "long") -> Path:
    """The quick scenario made big enough that a run lasts far longer than the test waits (a
    24 x 24 m arena was explored fully within the wait once recorded planar runs got faster;
    the sweeps walk legged since planar runs of 40 x 40 m got as fast)."""
    p = tmp_path / f"{name}.yaml"
    p.write_text(QUICK.read_text().replace("name: quick", f"name: {name}")
                 .replace("size_m: [8.0, 8.0]", "size_m: [40.0, 40.0]")
                 .replace("target_coverage: 0.9", "target_coverage: 1.0")
                 .replace("max_decisions: 60", "max_decisions: 3000")
                 .replace("explorer: {name: tour}", "explorer: {name: frontier}"))
    return p


def _cli(args: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "sim", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, cwd=cwd, env={**os.environ, "PYTHONPATH": str(ROOT)},
        start_new_session=True,  # its own process group, as a shell job has
    )


def _verified(rrd: Path) -> None:
    out = subprocess.run([str(RERUN), "rrd", "verify", str(rrd)], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr


def test_sigterm_legged_run(tmp_path: Path, wait_until_moving) -> None:
    scen = _long(tmp_path)
    rrd, out = tmp_path / "run.rrd", tmp_path / "summary.json"
    proc = _cli(["run", str(scen), "--rrd", str(rrd), "--summary", str(out), "--no-progress"],
                tmp_path)
    wait_until_moving([rrd], proc, timeout=180.0)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    s = json.loads(out.read_text())
    assert s["status"] == "interrupted" and "SIGTERM" in s["reason"]
    assert s["locomotion"] == "legged" and len(s["coverage_at_decision"]) == s["decisions"]
    _verified(rrd)
    assert read_summary(rrd) == s


def _interrupt_two_runs(args: list[str], out: Path, cwd: Path, start_timeout: float,
                        wait_until_moving) -> None:
    """Start the sweep, SIGINT its process group once runs 0 and 1 have made moves, check the
    result: exit 130, one line, both runs stored as interrupted with verifying recordings."""
    proc = _cli(args, cwd)
    rrds = [out / "recordings" / "big" / f"{k}.rrd" for k in (0, 1)]
    wait_until_moving(rrds, proc, timeout=start_timeout)
    assert proc.poll() is None, proc.communicate()
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "resume" in err
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["seed"], r["status"]) for r in rows] == [("0", "interrupted"),
                                                        ("1", "interrupted")]
    for k, rrd in enumerate(rrds):
        _verified(rrd)
        stored = json.loads(result_path(out, "big", k).read_text())
        assert stored["status"] == "interrupted" and int(stored["decisions"]) >= 1
        assert read_summary(rrd)["decisions"] == stored["decisions"]


def test_ctrl_c_sweep_is_resumable(tmp_path: Path, wait_until_moving) -> None:
    """Ctrl-C in a terminal (SIGINT to the job's process group) mid-sweep."""
    scen = _long(tmp_path, "big")
    out = tmp_path / "sweep"
    args = ["sweep", str(scen), "--seeds", "0:3", "--workers", "2", "--out", str(out),
            "--locomotion", "legged", "--recordings", "--no-progress"]
    _interrupt_two_runs(args, out, tmp_path, 180.0, wait_until_moving)
    assert not (out / "recordings" / "big" / "2.rrd").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] and summary["not_run"] == 1
    assert summary["scenarios"]["big"]["coverage"]["median"] is None, "no finished run"
    # A resumed sweep (the same command) runs all three again: none counts as finished.
    specs = plan([scen], range(3), field_overrides(locomotion="legged"), out, recordings=True)
    todo, done = pending(specs, out)
    assert [s.seed for s in todo] == [0, 1, 2] and done == []


def test_killed_worker_is_not_a_finished_run(tmp_path: Path) -> None:
    """A worker killed mid-run (SIGKILL, as the OOM killer does): an error row, nothing stored
    as finished, so the resumed sweep runs it again; the sweep itself ends normally."""
    psutil = pytest.importorskip("psutil")
    scen = _long(tmp_path, "kill")
    out = tmp_path / "k"
    specs = plan([scen], range(1), field_overrides(locomotion="legged"), out, recordings=True)
    got: dict = {}
    t = threading.Thread(target=lambda: got.update(o=run_sweep(
        specs, out, workers=1, progress=False, handle_signals=False)))
    t.start()
    rrd = out / "recordings" / "kill" / "0.rrd"
    deadline = time.monotonic() + 120
    while not rrd.exists():
        assert time.monotonic() < deadline and t.is_alive(), "the run did not start"
        time.sleep(0.2)
    time.sleep(1.0)
    workers = [p for p in psutil.Process().children(recursive=True)
               if any(f.path == str(rrd) for f in p.open_files())]
    assert len(workers) == 1
    workers[0].kill()
    t.join(120)
    assert not t.is_alive()
    res = got["o"]
    assert [r["status"] for r in res.rows] == ["error"] and res.exit_code == 1
    assert "BrokenProcessPool" in res.rows[0]["error"]
    assert not result_path(out, "kill", 0).exists()
    assert [s.seed for s in pending(specs, out)[0]] == [0]


def test_ctrl_c_ray_sweep_is_resumable(tmp_path: Path, wait_until_moving) -> None:
    """The same Ctrl-C on the Ray backend (a local Ray instance started by the sweep)."""
    pytest.importorskip("ray", reason="Ray is optional: pip install 'trailblaze[ray]'")
    scen = _long(tmp_path, "big")
    out = tmp_path / "sweep"
    args = ["sweep", str(scen), "--seeds", "0:2", "--workers", "2", "--out", str(out),
            "--locomotion", "legged", "--recordings", "--no-progress", "--backend", "ray"]
    _interrupt_two_runs(args, out, tmp_path, 300.0, wait_until_moving)
    specs = plan([scen], range(2), field_overrides(locomotion="legged"), out, recordings=True)
    todo, done = pending(specs, out)
    assert [s.seed for s in todo] == [0, 1] and done == []
