"""Same scenario and seed, same run (grid and physics); a recording is enough to re-run it."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from rerun.chunk import RrdReader

from trailblaze.resources import CHECKPOINT_DIR, SCENARIOS_DIR
from trailblaze.sim.batch.sweep import field_overrides, plan, run_sweep
from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.recording.writer import read_summary
from trailblaze.sim.scenario.loading import override, parse_scenario

ROOT = Path(__file__).resolve().parents[3]
QUICK = SCENARIOS_DIR / "quick.yaml"
GNN = "sga" if (CHECKPOINT_DIR / "sga.pt").is_file() else "frontier"
TIMING = {"wall_time_s", "real_time_factor", "error", "sweep"}
"""Keys allowed to differ between two runs of one seed."""
REPLAY_KEYS = ("seed", "locomotion", "max_decisions", "greedy", "target_coverage")


def _same(a: dict, b: dict) -> dict:
    """The keys where two summaries differ (timing excluded)."""
    keys = (set(a) | set(b)) - TIMING
    return {k: (a.get(k), b.get(k)) for k in keys if a.get(k) != b.get(k)}


def _text(rrd: Path, entity: str) -> str:
    """A static text document stored in a recording."""
    for chunk in RrdReader(str(rrd)).stream():
        if chunk.entity_path.strip("/") != entity:
            continue
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if name.endswith("TextDocument:text"):
                rows = [v for row in batch.column(name).to_pylist() if row for v in row]
                if rows:
                    return rows[-1]
    raise AssertionError(f"{entity} not in {rrd}")


@pytest.mark.parametrize(("explorer", "mode", "decisions"),
                         [("random", "planar", 6), (GNN, "legged", 3)])
def test_same_seed_identical_summary_and_replay(explorer: str, mode: str, decisions: int,
                                                quick_scenario,
                                                tmp_path: Path) -> None:
    s = quick_scenario(explorer, mode, 11, decisions)
    rrd = tmp_path / "a.rrd"
    a = run_scenario(s, scenario_path=QUICK, rrd_path=rrd, handle_signals=False).summary
    b = run_scenario(s, scenario_path=QUICK, rrd_path=None, handle_signals=False).summary
    assert a["decisions"] == decisions and a["status"] == "budget_spent"
    assert _same(a, b) == {}
    # The recording alone re-runs it: scenario text, seed, explorer, overrides, versions.
    stored = read_summary(rrd)
    assert stored == a
    assert stored["versions"]["mujoco"] and stored["versions"]["numpy"]
    assert len(stored["scenario_sha256"]) == 64
    if stored["checkpoint"] is not None:
        assert len(stored["checkpoint"]["sha256"]) == 64
    text = _text(rrd, "scenario")
    replay = parse_scenario(yaml.safe_load(text), "recording")
    replay = override(replay, {
        "seed": stored["seed"], "locomotion": stored["locomotion"],
        "explorer.name": stored["explorer"], "explorer.greedy": stored["greedy"],
        "limits.max_decisions": stored["max_decisions"],
        "limits.target_coverage": stored["target_coverage"]})
    c = run_scenario(replay, scenario_path=QUICK, rrd_path=None, handle_signals=False).summary
    assert _same(a, c) == {}


def test_seed_changes_the_run(quick_scenario) -> None:
    a = run_scenario(quick_scenario("random", "planar", 1, 4), scenario_path=QUICK,
                     handle_signals=False).summary
    b = run_scenario(quick_scenario("random", "planar", 2, 4), scenario_path=QUICK,
                     handle_signals=False).summary
    assert (a["start_cell"], a["coverage_at_decision"]) != (b["start_cell"],
                                                            b["coverage_at_decision"])


def test_sweep_worker_matches_a_direct_run(tmp_path: Path, quick_scenario) -> None:
    """A run in a sweep worker process equals the same seed run here."""
    out = tmp_path / "sw"
    specs = plan([QUICK], [5], field_overrides("random", "planar", 4), out)
    res = run_sweep(specs, out, workers=1, progress=False, handle_signals=False)
    import json

    from trailblaze.sim.batch.sweep import result_path

    swept = json.loads(result_path(out, "quick", 5).read_text())
    direct = run_scenario(quick_scenario("random", "planar", 5, 4), scenario_path=QUICK,
                          handle_signals=False).summary
    assert res.ran == 1
    diff = _same(swept, direct)
    assert set(diff) <= {"scenario_path"}, diff
