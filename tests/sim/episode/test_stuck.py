"""A robot that cannot make progress ends its run as ``stuck`` instead of spending its budget."""

from __future__ import annotations

from pathlib import Path

import pytest

from trailblaze import contracts as C
from trailblaze.sim.episode.runner import EXIT_CODES, run_scenario
from trailblaze.sim.gate.report import ended_where
from trailblaze.sim.recording.events import event_table
from trailblaze.sim.recording.reader import read_recording
from trailblaze.sim.scenario.loading import load_scenario, override, resolve_scenario

BOXED_IN = """\
name: boxed_in
seed: 0
arena:
  size_m: [7.0, 7.0]
  cell_size_m: 1.0
  obstacles:
    boxes: {height_m: 0.6}
    explicit:
{boxes}
  walls: {enabled: true}
robot:
  lidar: {beams: 720, range_m: 4.0, mount_height_m: 0.1}
start: [3, 3]
explorer: {name: frontier}
locomotion: planar
limits: {max_decisions: 500, stuck_decisions: STUCK, target_coverage: 0.99}
"""
# A 3 x 3-cell pocket (x, y in [2, 5]) fenced by thin walls just outside it; the north fence
# has a 0.3 m gap: the LiDAR sees out through it (frontiers beyond), the 0.44 m body cannot
# pass. No fence covers a cell centre, so every cell is free in the ground truth and the start
# passes the start check: the robot is boxed in only as a body.
FENCE = [((1.95, 3.5), (0.05, 1.6)), ((5.05, 3.5), (0.05, 1.6)), ((3.5, 1.95), (1.6, 0.05)),
         ((2.65, 5.05), (0.7, 0.05)), ((4.35, 5.05), (0.7, 0.05))]


def _boxed_in(tmp_path: Path, stuck: int) -> Path:
    boxes = "\n".join(f"      - {{shape: box, center_m: [{x}, {y}], half_extent_m: [{hx}, {hy}]}}"
                      for (x, y), (hx, hy) in FENCE)
    p = tmp_path / "boxed_in.yaml"
    p.write_text(BOXED_IN.replace("{boxes}", boxes).replace("STUCK", str(stuck)))
    return p


def test_a_boxed_in_robot_ends_stuck_within_the_configured_decisions(tmp_path: Path) -> None:
    path = _boxed_in(tmp_path, 12)
    rrd = tmp_path / "boxed_in.rrd"
    s = run_scenario(load_scenario(path), scenario_path=path, rrd_path=rrd,
                     handle_signals=False).summary
    assert s["status"] == "stuck" and EXIT_CODES["stuck"] == 1, s["reason"]
    assert "frontier cells left" in s["reason"] and s["decisions"] < 100
    i, j = s["stuck_cell"]
    assert 2 <= i <= 4 and 2 <= j <= 4  # in the pocket
    assert s["collisions"] == 0
    # Where and when: the cell, its centre in the world, the decision it was declared at.
    at = s["stuck"]
    assert at["cell"] == [i, j] and at["decision"] == s["decisions"]
    assert at["idle_decisions"] >= 12 and at["frontier_cells"] > 0
    assert at["position_m"] == [j + 0.5, i + 0.5]  # 1 m cells, origin at the arena corner
    assert C.problems(s, C.RunSummary) == []
    table, _ = event_table(read_recording(rrd, ("events",)))
    k = table["kind"].index("stuck")
    assert table["decision"][k] == s["decisions"] and f"cell {[i, j]}" in table["what"][k]
    assert ended_where(s) == (f"stuck in cell {[i, j]} at ({j + 0.5:.2f}, {i + 0.5:.2f}) m, "
                              f"declared at decision {s['decisions']}")


def test_stuck_detection_off_spends_the_budget(tmp_path: Path) -> None:
    path = _boxed_in(tmp_path, 0)
    sc = load_scenario(path)
    sc = sc.model_copy(update={"limits": sc.limits.model_copy(update={"max_decisions": 30})})
    s = run_scenario(sc, scenario_path=path, handle_signals=False).summary
    assert s["status"] == "budget_spent" and s["decisions"] == 30 and s["stuck_cell"] is None
    assert s["stuck"] is None


@pytest.mark.slow
def test_legged_seed_600_walks_back_out_of_the_cell_that_trapped_it() -> None:
    """Issue 14 (nominal, seed 600, legged sga): decision 33 ends in cell (16, 20), where the
    scan blocks every exit and the cell it came from reads blocked (a hit in its footprint
    box). Only the null move was left, and with ``stuck_decisions`` 5 the run ended stuck at
    decision 38; the escape walks back west and the run goes on. The footprint is the one the
    trap was found with (0.40 m long; the default grew to 0.45 m after, which takes this seed
    another way)."""
    sc = override(load_scenario(resolve_scenario("nominal")), {
        "seed": 600, "locomotion": "legged", "limits.max_decisions": 40, "explorer.name": "sga",
        "limits.stuck_decisions": 5, "robot.footprint_m": [0.40, 0.22]})
    s = run_scenario(sc, handle_signals=False).summary
    assert s["status"] == "budget_spent" and s["stuck"] is None, s["reason"]
    assert s["decisions"] == 40 and s["final_cell"] != [16, 20]
    assert s["escapes"] >= 1 and s["collisions"] == 0
    assert C.problems(s, C.RunSummary) == []


def test_a_robot_pacing_known_cells_ends_stuck(tmp_path: Path) -> None:
    """The random explorer walks to and fro in the pocket, so its cell keeps changing (the
    ``stuck_decisions`` rule, switched off here, never fires); no scan finds anything new, so
    ``stuck_map_decisions`` ends the run (legged nominal seed 628 paced a pocket it could not
    leave for all 2,500 decisions before this rule)."""
    path = _boxed_in(tmp_path, 0)
    sc = override(load_scenario(path), {"explorer.name": "random",
                                        "limits.stuck_map_decisions": 20})
    s = run_scenario(sc, scenario_path=path, handle_signals=False).summary
    assert s["status"] == "stuck", s["reason"]
    at = s["stuck"]
    assert at["kind"] == "pacing" and at["idle_decisions"] == 20 and at["frontier_cells"] > 0
    assert "paced known cells" in s["reason"] and s["decisions"] < 60
    assert s["distance_m"] > 2.0  # it did walk about
    assert s["collisions"] == 0
    assert C.problems(s, C.RunSummary) == []
