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


def test_an_occupied_cell_seen_only_from_afar_is_looked_at_from_beside_it() -> None:
    """hardware_like seed 107 (30 ms lag): a box edge's hit, off by the odometry's pose
    error, marked the corner cell beside the box occupied; its centre lay out of the
    LiDAR's 2.12 m from every cell the robot scanned from, so nothing freed it and no
    unknown cell was left. Its free axial neighbours become targets; once the robot has
    scanned from one of them, nothing more is added."""
    layout = ["....",
              "....",
              "#...",
              "#..."]  # row 0 first: (2, 0) a box, (3, 0) the phantom, nothing unknown
    amap = OccupancyMap(GridSpec(4, 4))
    amap.state[...] = np.array([[_CODE[c] for c in row] for row in layout])
    ep = Episode(platform=None)
    ep.map, ep.cell = amap, (0, 2)
    ep.visits = np.zeros(amap.grid.shape, dtype=np.int32)
    for c in [(0, 2), (0, 3), (1, 3)]:
        ep.visits[c] += 1
    ep.context = MapContext.build(amap.nav_state(), ep.cell)
    assert not ep.context.frontier.any()
    assert second_look(ep)
    # Beside (2, 0): (1, 0), (2, 1); beside (3, 0): (3, 1); (2, 0) is beside (3, 0) but a box.
    assert {tuple(c) for c in np.argwhere(ep.context.frontier)} == {(1, 0), (2, 1), (3, 1)}
    ep.visits[2, 1] += 1  # scanned from beside (2, 0); (3, 0) still unlooked at
    ep.context = MapContext.build(amap.nav_state(), ep.cell)
    assert second_look(ep)
    assert {tuple(c) for c in np.argwhere(ep.context.frontier)} == {(3, 1)}
    ep.visits[3, 1] += 1
    ep.context = MapContext.build(amap.nav_state(), ep.cell)
    assert not second_look(ep)


def _pocket() -> Episode:
    """A 3 x 5 map, robot at (0, 0): the paths out of the pocket {(0, 0), (0, 1)} read too
    tight for the body (east of (0, 1), north of both), the frontier cells beside the unknown
    (2, 5) lie outside. The robot walked in along (1, 2) -> (0, 1) -> (0, 0)."""
    amap = OccupancyMap(GridSpec(3, 6), clearance=0.2)
    amap.state[...] = FREE
    amap.state[2, 5] = UNKNOWN
    amap.east_blocked[0, 1] = True
    amap.north_blocked[0, 0] = amap.north_blocked[0, 1] = True
    ep = Episode(platform=None)
    ep.map, ep.cell = amap, (0, 0)
    ep.visits = np.zeros(amap.grid.shape, dtype=np.int32)
    ep.visits[0, 0] = ep.visits[0, 1] = ep.visits[1, 2] = 1
    ep.trail = [(1, 3), (1, 2), (0, 1)]
    move_ok = np.ones(9, dtype=bool)
    move_ok[[5, 6, 7, 8]] = False  # east, north and the diagonals out read blocked
    move_ok[3] = True  # west: off the map, the context drops it
    ep.context = MapContext.build(amap.nav_state(), ep.cell, move_ok=move_ok)
    return ep


def test_a_robot_in_a_pocket_is_walked_back_along_the_legs_it_came_by() -> None:
    """hardware_like seed 117 (30 ms lag): the scans after a diagonal closed every way out
    of the cells it reached; the run ended ``explored`` at 0.962 with frontiers outside.
    ``way_out`` makes the move back along the trail the only one (with standing still),
    one leg per decision, until a frontier is reachable."""
    from trailblaze.sim.episode.ends import way_out

    ep = _pocket()
    assert reachable_frontiers(ep) == 0
    assert way_out(ep)
    assert ep.escape == 5 and ep.trail == [(1, 3), (1, 2), (0, 1)]  # east, to (0, 1)
    assert set(np.flatnonzero(ep.context.feasible)) == {4, 5}
    # Arrived at (0, 1) (the escape popped it): the next leg is the diagonal to (1, 2).
    ep.trail.pop()
    ep.cell, ep.escape = (0, 1), None
    ep.context = MapContext.build(ep.map.nav_state(), ep.cell, move_ok=np.array(
        [False, False, False, True, True, False, False, False, False]))
    assert way_out(ep) and ep.escape == 8 and ep.trail == [(1, 3), (1, 2)]


def test_no_way_out_without_a_trail_or_when_a_frontier_is_reachable() -> None:
    from trailblaze.sim.episode.ends import way_out

    ep = _pocket()
    ep.trail = []
    assert not way_out(ep)
    ep = _pocket()
    ep.map.north_blocked[0, 0] = False  # the way north opens: (1, 0) reaches the frontier
    ep.context = MapContext.build(ep.map.nav_state(), ep.cell, move_ok=np.array(
        [False, False, False, False, True, False, False, True, False]))
    assert reachable_frontiers(ep) == 1 and not way_out(ep)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [107, 117])
def test_hardware_like_with_30_ms_lag_reaches_the_target_after_the_look_and_the_way_out(
        seed: int) -> None:
    """The two mechanisms on the runs that showed them, with the explorer they were found
    with (``utility``, the default then): 107 (a phantom corner seen only from afar) and 117
    (a pocket). (``tour`` never walks into 117's pocket: it ends ``explored`` at 0.962 with the
    corner behind a passage too tight for the body.)"""
    from trailblaze.sim.episode.runner import run_scenario

    sc = override(load_scenario(resolve_scenario("realism/hardware_like")),
                  {"seed": seed, "robot.actuation.latency_s": 0.03, "explorer.name": "utility"})
    s = run_scenario(sc, handle_signals=False).summary
    assert s["status"] == "target_reached" and s["coverage"] == 1.0, s["end_reason"]
    assert s["collisions"] == 0 and s["fall"] is None
    # 117 walked into its pocket while the corner look of a diagonal mapped with the true pose;
    # since it maps with the estimate it no longer does (0 escapes): the way out is tested on
    # the pocket's map above.
