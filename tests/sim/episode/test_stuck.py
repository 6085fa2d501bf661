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


def test_a_boxed_in_robot_has_explored_all_it_can_reach(tmp_path: Path) -> None:
    """The frontiers seen through the gap are out of the body's reach: once every frontier
    cell of the pocket is scanned from, nothing reachable is left (``explored``, exit 0),
    however many decisions are left."""
    path = _boxed_in(tmp_path, 12)
    rrd = tmp_path / "boxed_in.rrd"
    s = run_scenario(load_scenario(path), scenario_path=path, rrd_path=rrd,
                     handle_signals=False).summary
    assert s["status"] == "explored" and EXIT_CODES["explored"] == 0, s["reason"]
    assert "no reachable frontier left" in s["end_reason"] and s["decisions"] < 30
    i, j = s["final_cell"]
    assert 2 <= i <= 4 and 2 <= j <= 4  # in the pocket
    assert s["collisions"] == 0 and s["stuck"] is None and s["coverage"] < 0.5
    # Its own map: the pocket's frontier cells scanned from ("f"); the ones it never scanned
    # from ("F") all lie outside the pocket, seen through the gap, out of the body's reach.
    m = s["final_map"]
    never = [(i, j) for i, row in enumerate(m) for j, c in enumerate(row) if c == "F"]
    assert never and all(not (2 <= i <= 4 and 2 <= j <= 4) for i, j in never), m
    assert C.problems(s, C.RunSummary) == []


PACER = """\
import numpy as np


class Pacer:
    \"\"\"To and fro between the start cell and one neighbour (or nowhere: STILL).\"\"\"

    def reset(self, rng):
        self.first, self.out = None, True

    def act(self, view):
        if STILL:
            return 4
        if self.first is None:
            self.first = next(a for a in range(9) if a != 4 and view.feasible[a])
            self.back = int(np.flatnonzero((view.moves == -view.moves[self.first]).all(1))[0])
        a = self.first if self.out else self.back
        self.out = not self.out
        return a
"""


def _pacer(tmp_path: Path, still: bool = False) -> str:
    p = tmp_path / "pacer.py"
    p.write_text(PACER.replace("STILL", str(still)))
    return f"{p}:Pacer"


def _lab(tmp_path: Path, explorer: str, rrd: Path | None = None, **more: object) -> dict:
    sc = override(load_scenario(resolve_scenario("lab_6x5")), {
        "explorer.name": explorer, "locomotion": "planar", "limits.max_decisions": 60,
        "seed": 0, **more})
    return run_scenario(sc, scenario_path=resolve_scenario("lab_6x5"), rrd_path=rrd,
                        handle_signals=False).summary


def test_stuck_detection_off_spends_the_budget(tmp_path: Path) -> None:
    s = _lab(tmp_path, _pacer(tmp_path), **{"limits.pacing_decisions": 0,
                                             "limits.stuck_decisions": 0})
    assert s["status"] == "budget_spent" and s["decisions"] == 60 and s["stuck_cell"] is None
    assert s["stuck"] is None and "reachable frontier cells left" in s["end_reason"]


@pytest.mark.slow
def test_legged_seed_600_walks_back_out_of_the_cell_that_trapped_it() -> None:
    """Issue 14 (nominal, seed 600, legged sga): decision 33 ends in cell (16, 20), where the
    scan blocks every exit and the cell it came from reads blocked (a hit in its footprint
    box). Only the null move was left, and with ``stuck_decisions`` 5 the run ended stuck at
    decision 38; the escape walks back west and the run goes on. The footprint is the one the
    trap was found with (0.40 m long; the default grew to 0.45 m after, which takes this seed
    another way), and so is the Go1 (``legacy``). Since the walker feeds the joints' damping
    forward (the actuation-lag work) this seed no longer walks into the trap at all, so the
    escape is not always needed here any more; the escape itself is tested on the grid
    (tests/policy/explorers/test_episode.py::test_a_cell_that_turns_out_a_trap_offers_the_way_back_it_was_walked_in).
    What stays: the run is not declared stuck, does not end in the trap cell, no collision."""
    sc = override(load_scenario(resolve_scenario("nominal")), {
        "seed": 600, "locomotion": "legged", "limits.max_decisions": 40, "explorer.name": "sga",
        "limits.stuck_decisions": 5, "robot.footprint_m": [0.40, 0.22],
        "robot.model_revision": "legacy"})
    s = run_scenario(sc, handle_signals=False).summary
    assert s["status"] == "budget_spent" and s["stuck"] is None, s["reason"]
    assert s["decisions"] == 40 and s["final_cell"] != [16, 20]
    assert s["collisions"] == 0
    assert C.problems(s, C.RunSummary) == []


def test_a_two_cell_pacer_in_the_lab_arena_ends_stuck_within_its_budget(tmp_path: Path
                                                                         ) -> None:
    """lab_6x5 has 30 cells: the pacing window scales to 15 decisions (it was 300, more than
    any lab budget, so a pacer spent its budget unflagged)."""
    rrd = tmp_path / "pacer.rrd"
    s = _lab(tmp_path, _pacer(tmp_path), rrd)
    assert s["status"] == "stuck" and EXIT_CODES["stuck"] == 1, s["reason"]
    at = s["stuck"]
    assert at["kind"] == "pacing" and at["cells"] == 2 and at["frontier_cells"] > 0
    assert s["decisions"] <= 20 and at["idle_decisions"] == 15
    assert s["end_reason"].startswith("pacing between 2 cells (")
    assert "reachable frontier cells left" in s["end_reason"]
    assert s["explorer_sha256"] and len(s["explorer_sha256"]) == 64
    assert C.problems(s, C.RunSummary) == []
    i, j = at["cell"]  # where and when: in the recording and in words
    table, _ = event_table(read_recording(rrd, ("events",)))
    k = table["kind"].index("stuck")
    assert table["decision"][k] == s["decisions"] and f"cell {[i, j]}" in table["what"][k]
    assert ended_where(s) == (f"stuck in cell {[i, j]} at ({j + 0.5:.2f}, {i + 0.5:.2f}) m, "
                              f"declared at decision {s['decisions']}")


def test_standing_still_is_named(tmp_path: Path) -> None:
    s = _lab(tmp_path, _pacer(tmp_path, still=True))
    assert s["status"] == "stuck" and s["stuck"]["kind"] == "still", s["reason"]
    assert s["end_reason"].startswith("standing still in cell ") and s["decisions"] <= 20


def test_utility_is_not_flagged_in_the_lab_arenas() -> None:
    """A shortest trip through known cells never revisits a cell: the explorer of record
    finishes every lab seed it is gated on without a stuck end."""
    for name in ("lab_4x5", "lab_6x5"):
        for seed in range(3):
            sc = override(load_scenario(resolve_scenario(name)), {
                "seed": seed, "locomotion": "planar"})
            s = run_scenario(sc, handle_signals=False).summary
            assert s["status"] in ("target_reached", "explored"), (name, seed, s["reason"])


POCKET = """\
name: pocket
seed: 0
arena:
  size_m: [8.0, 6.0]
  cell_size_m: 1.0
  obstacles:
    boxes: {height_m: 0.6}
    explicit:
      - {shape: box, center_m: [6.5, 3.5], half_extent_m: [1.6, 0.45]}
      - {shape: box, center_m: [5.5, 5.0], half_extent_m: [0.45, 1.1]}
  walls: {enabled: true}
robot:
  lidar: {beams: 360, range_m: 4.0, mount_height_m: 0.1}
start: [1, 1]
explorer: {name: frontier}
locomotion: planar
limits: {max_decisions: 200, target_coverage: 0.99}
"""


def test_a_world_with_an_unreachable_pocket_ends_explored_exit_0(tmp_path: Path,
                                                                 capsys) -> None:
    """Four cells walled off in a corner: the robot sees everything else, finds no
    reachable frontier and ends ``explored`` (a normal end), not ``stuck`` nor a spent
    budget, with the pocket unknown in its own map."""
    from trailblaze.sim.cli import main

    p = tmp_path / "pocket.yaml"
    p.write_text(POCKET)
    summary = tmp_path / "s.json"
    assert main(["run", str(p), "--summary", str(summary), "--rrd", str(tmp_path / "r.rrd")]
                ) == 0
    import json

    s = json.loads(summary.read_text())
    assert s["status"] == "explored", s["reason"]
    assert 0.85 < s["coverage"] < 0.99 and s["decisions"] < 30
    top = s["final_map"][-2:]  # rows 4-5, the pocket in columns 6-7
    assert all(row[6:] == "??" for row in top), s["final_map"]
    assert "explored" in capsys.readouterr().err
