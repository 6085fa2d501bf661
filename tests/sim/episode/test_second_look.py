"""The second look: a run whose map can be wrong does not end ``explored`` while an unknown
cell hides behind a blocked cell the robot has not yet scanned from beside."""

from __future__ import annotations

import numpy as np
import pytest

from trailblaze.policy.explorers.episode import Episode
from trailblaze.policy.graph.paper import MapContext
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN, GridSpec
from trailblaze.policy.mapping.occupancy import OccupancyMap
from trailblaze.sim.episode.ends import map_can_be_wrong, reachable_frontiers, second_look
from trailblaze.sim.scenario.loading import load_scenario, override, resolve_scenario

# Row 0 first. The unknown corner (2, 3) borders only blocked cells: no frontier is left.
LAYOUT = ["....",
          "..##",
          "..#?"]
_CODE = {".": FREE, "#": OCCUPIED, "?": UNKNOWN}


def _episode(visited: list[tuple[int, int]]) -> Episode:
    amap = OccupancyMap(GridSpec(3, 4))
    amap.state[...] = np.array([[_CODE[c] for c in row] for row in LAYOUT])
    ep = Episode(platform=None)
    ep.map, ep.cell = amap, (0, 0)
    ep.visits = np.zeros(amap.grid.shape, dtype=np.int32)
    for c in visited:
        ep.visits[c] += 1
    ep.context = MapContext.build(amap.nav_state(), ep.cell)
    return ep


def test_cells_beside_a_blocked_cell_that_hides_an_unknown_one_become_targets() -> None:
    ep = _episode([(0, 0), (1, 0)])
    assert not ep.context.frontier.any() and reachable_frontiers(ep) == 0
    assert second_look(ep)
    # The free cells next to (1, 2), (1, 3) and (2, 2) that the robot has not scanned from.
    want = {(0, 1), (0, 2), (0, 3), (1, 1), (2, 1)}
    assert {tuple(c) for c in np.argwhere(ep.context.frontier)} == want
    assert {tuple(c) for c in ep.context.frontier_cells} == want
    assert reachable_frontiers(ep, count=True) == len(want)


def test_once_scanned_from_beside_every_such_cell_nothing_is_added() -> None:
    ep = _episode([(0, 0), (1, 0), (0, 1), (0, 2), (0, 3), (1, 1), (2, 1)])
    assert not second_look(ep)
    assert not ep.context.frontier.any() and reachable_frontiers(ep) == 0


@pytest.mark.parametrize(("name", "sets", "wrong"), [
    ("nominal", {}, False),
    ("nominal", {"robot.lidar.noise_std_m": 0.01}, True),
    ("nominal", {"robot.lidar.dropout": 0.01}, True),
    ("nominal", {"robot.localization.mode": "odometry"}, True),
    ("realism/hardware_like", {}, True),
])
def test_only_maps_that_can_hold_a_false_hit_get_the_second_look(name, sets, wrong) -> None:
    sc = override(load_scenario(resolve_scenario(name)), sets)
    assert map_can_be_wrong(sc) is wrong


@pytest.mark.slow
def test_hardware_like_seed_6_reaches_the_target_after_a_second_look() -> None:
    """The run that failed the hardware gate: odometry drift put a box edge's hit into the
    free cell (3, 5) before any beam saw its centre, which hid the corner (4, 5) behind it
    with no frontier left (``explored`` at 0.923). Scanning from beside it frees both."""
    from trailblaze.sim.episode.runner import run_scenario

    sc = override(load_scenario(resolve_scenario("realism/hardware_like")), {"seed": 6})
    s = run_scenario(sc, handle_signals=False).summary
    assert s["status"] == "target_reached" and s["coverage"] == 1.0, s["end_reason"]
    assert s["collisions"] == 0 and s["fall"] is None
