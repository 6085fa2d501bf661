"""End-to-end physics runs of the quick scenario: both locomotion modes, determinism, Ctrl-C."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from trailblaze.resources import CHECKPOINT_DIR, SCENARIOS_DIR
from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.recording.writer import read_summary
from trailblaze.sim.scenario.loading import load_scenario, override

ROOT = Path(__file__).resolve().parents[3]
QUICK = SCENARIOS_DIR / "quick.yaml"
EXPLORER = "sga" if (CHECKPOINT_DIR / "sga.pt").is_file() else "frontier"
"""The shipped policy once its checkpoint exists, the frontier baseline until then."""
DESIGN_KEYS = {
    "scenario", "scenario_sha256", "seed", "explorer", "locomotion", "status", "coverage",
    "decisions", "interventions", "collisions", "coverage_at_decision", "distance_m",
    "sim_time_s", "wall_time_s", "real_time_factor",
}
TIMING_KEYS = {"wall_time_s", "real_time_factor"}


@pytest.mark.parametrize("mode", ["legged", "planar"])
def test_quick_runs_end_to_end(mode: str, tmp_path: Path) -> None:
    rrd, out = tmp_path / "run.rrd", tmp_path / "summary.json"
    argv = ["run", str(QUICK), "--explorer", EXPLORER, "--locomotion", mode, "--rrd", str(rrd),
            "--summary", str(out), "--no-progress"]
    assert main(argv) == 0
    s = json.loads(out.read_text())
    assert DESIGN_KEYS <= set(s)
    assert s["status"] == "target_reached", s["reason"]
    assert s["locomotion"] == mode and s["explorer"] == EXPLORER
    assert s["coverage"] >= 0.9 and s["decisions"] >= 1
    cov = s["coverage_at_decision"]
    assert len(cov) == s["decisions"] and cov[-1] == s["coverage"]
    assert all(b >= a for a, b in zip(cov, cov[1:], strict=False)), "coverage never shrinks"
    assert 0 <= s["interventions"] <= s["decisions"]
    assert s["distance_m"] >= 0.9 * s["decisions"] - 1e-9 or s["interventions"] > 0
    assert s["sim_time_s"] > 0 and s["real_time_factor"] > 0
    assert s["scenario_sha256"] == hashlib.sha256(QUICK.read_bytes()).hexdigest()
    assert s["versions"]["mujoco"]
    if EXPLORER == "sga":
        assert len(s["checkpoint"]["sha256"]) == 64
    assert read_summary(rrd) == s


def _run(seed: int, mode: str = "planar") -> dict:
    sc = override(load_scenario(QUICK), {"explorer.name": EXPLORER, "locomotion": mode,
                                         "seed": seed})
    return run_scenario(sc, scenario_path=QUICK, rrd_path=None, handle_signals=False).summary


@pytest.mark.parametrize("mode", ["planar", "legged"])
def test_same_seed_same_summary(mode: str) -> None:
    a, b = _run(3, mode), _run(3, mode)
    assert {k: v for k, v in a.items() if k not in TIMING_KEYS} == {
        k: v for k, v in b.items() if k not in TIMING_KEYS
    }
    c = _run(4, mode)
    assert (c["start_cell"], c["coverage_at_decision"]) != (a["start_cell"],
                                                            a["coverage_at_decision"])


def test_budget_spent(tmp_path: Path) -> None:
    out = tmp_path / "s.json"
    argv = ["run", str(QUICK), "--explorer", EXPLORER, "--locomotion", "planar",
            "--max-decisions", "2", "--rrd", str(tmp_path / "r.rrd"), "--summary", str(out),
            "--no-progress"]
    assert main(argv) == 0
    s = json.loads(out.read_text())
    assert s["status"] == "budget_spent" and s["decisions"] == 2


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_mid_run_is_clean(sig: signal.Signals, tmp_path: Path, wait_until_moving) -> None:
    """Ctrl-C / SIGTERM: the move in progress ends, then summary and recording are written."""
    scen = tmp_path / "long.yaml"
    scen.write_text(QUICK.read_text().replace("name: quick", "name: long")
                    .replace("size_m: [8.0, 8.0]", "size_m: [24.0, 24.0]")
                    .replace("target_coverage: 0.9", "target_coverage: 1.0")
                    .replace("max_decisions: 60", "max_decisions: 5000\n  stuck_decisions: 0")
                    .replace("max_sim_time_s: 600.0", "max_sim_time_s: 36000.0"))
    rrd, out = tmp_path / "run.rrd", tmp_path / "summary.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "sim", "run", str(scen), "--explorer", "frontier", "--locomotion",
         "legged", "--rrd",  # planar runs of this arena now end within the wait
         str(rrd), "--summary", str(out), "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    wait_until_moving([rrd], proc, timeout=180.0)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    s = json.loads(out.read_text())
    assert s["status"] == "interrupted" and s["decisions"] >= 1
    assert len(s["coverage_at_decision"]) == s["decisions"]
    verify = subprocess.run([str(Path(sys.executable).parent / "rerun"), "rrd", "verify",
                             str(rrd)], capture_output=True, text=True, timeout=60)
    assert verify.returncode == 0, verify.stdout + verify.stderr
    assert read_summary(rrd) == s


def test_min_clearance_is_in_the_summary(quick_scenario) -> None:
    s = run_scenario(quick_scenario("frontier", "planar", seed=3, decisions=12),
                     scenario_path=QUICK, handle_signals=False).summary
    assert s["collisions"] == 0
    assert s["min_clearance_m"] is not None and 0 < s["min_clearance_m"] < 1.0
