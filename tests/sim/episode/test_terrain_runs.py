"""Legged runs on uneven ground run to their end, and blocks below the LiDAR plane go unseen."""

from __future__ import annotations

import pytest

from trailblaze.resources import shipped_scenarios
from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.scenario.loading import load_scenario, override


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("kind", ["rough", "steps"])
def test_a_legged_run_on_uneven_ground_runs_to_its_end(kind: str, seed: int) -> None:
    path = shipped_scenarios()["realism/rough"]
    s = override(load_scenario(path), {"seed": seed, "limits.max_decisions": 4,
                                       "arena.terrain.kind": kind})
    got = run_scenario(s, scenario_path=path, handle_signals=False).summary
    assert got["status"] in ("budget_spent", "target_reached", "fell"), got["reason"]
    assert got["terrain"] == kind and got["decisions"] >= 1 and got["sim_time_s"] > 0
    assert isinstance(got["ground_contacts"], int)


def test_blocks_below_the_lidar_plane_are_walked_into() -> None:
    path = shipped_scenarios()["realism/low_obstacles"]
    runs = {}
    for h in (0.12, 0.6):
        s = override(load_scenario(path), {"limits.max_decisions": 12,
                                           "arena.obstacles.boxes.height_m": h})
        runs[h] = run_scenario(s, scenario_path=path, handle_signals=False).summary
    low, seen = runs[0.12], runs[0.6]
    assert low["collisions"] > 0 or low["status"] == "fell"
    assert seen["collisions"] == 0 and seen["status"] != "fell"
