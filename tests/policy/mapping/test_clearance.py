"""Body clearance: moves whose path passes too close to a LiDAR hit are not feasible."""

from __future__ import annotations

import numpy as np

from trailblaze.policy.explorers.base import AgentView
from trailblaze.policy.mapping.actions import action_index
from trailblaze.policy.mapping.clearance import (
    candidate_routes,
    clear_moves,
    route,
    segment_distance,
)
from trailblaze.policy.mapping.grid import FREE, GridSpec
from trailblaze.policy.mapping.occupancy import OccupancyMap, Scan, uniform_angles


def _scan_circle(grid: GridSpec, origin: np.ndarray, c: np.ndarray, r: float,
                 beams: int = 720) -> Scan:
    """A 360-degree scan of one cylinder (exact ray-circle intersection), range 5 m."""
    ang = uniform_angles(beams)
    d = np.stack([np.cos(ang), np.sin(ang)], 1)
    oc = origin - c
    b = d @ oc
    disc = b * b - (oc @ oc - r * r)
    t = np.where(disc >= 0, -b - np.sqrt(np.maximum(disc, 0)), np.inf)
    t = np.where(t > 0, t, np.inf)
    return Scan(origin, ang, np.minimum(t, 5.0), 5.0)


def test_segment_distance_matches_geometry() -> None:
    a, b = np.array([0.0, 0.0]), np.array([1.0, 0.0])
    pts = np.array([[0.5, 0.3], [-1.0, 0.0], [2.0, 1.0], [0.0, 0.0]])
    assert np.allclose(segment_distance(pts, a, b), [0.3, 1.0, np.sqrt(2), 0.0])


def test_cylinder_between_two_free_cells_blocks_the_move_only_with_clearance() -> None:
    grid = GridSpec(5, 5)
    origin = grid.cell_center(2, 1)
    # A thin cylinder on the border between cells (2, 1) and (2, 2): both centres are 0.5 m
    # from its axis, so the centre rule calls both cells free, but a body cannot pass.
    scan = _scan_circle(grid, origin, np.array([2.0, 2.5]), 0.2)
    east = action_index(0, 1)
    plain = OccupancyMap(grid, 6.0)
    plain.integrate(scan)
    plain.mark_free(np.array([[2, 2]]))
    assert plain.state[2, 2] == FREE
    assert AgentView(plain, (2, 1), np.zeros(grid.shape, np.int32)).context.feasible[east]
    safe = OccupancyMap(grid, 6.0, clearance=0.35)
    safe.integrate(scan)
    safe.mark_free(np.array([[2, 2]]))
    assert not clear_moves(safe, (2, 1))[east]
    assert not AgentView(safe, (2, 1), np.zeros(grid.shape, np.int32)).context.feasible[east]
    # Moving away from the cylinder stays feasible.
    assert clear_moves(safe, (2, 1))[action_index(0, -1)]


def test_diagonal_route_goes_round_the_blocked_side() -> None:
    grid = GridSpec(5, 5)
    m = OccupancyMap(grid, 6.0, clearance=0.3)
    m.mark_free(np.argwhere(np.ones(grid.shape, bool)))
    ne = action_index(1, 1)
    assert candidate_routes(m.nav_state(), (2, 2), ne) == [[(3, 2), (3, 3)], [(2, 3), (3, 3)]]
    # A hit point right on the first route's first leg: the robot goes the other way.
    m._hit_chunks.append(np.array([[2.5, 3.0]]))
    assert route(m, (2, 2), ne) == [(2, 3), (3, 3)]
    assert clear_moves(m, (2, 2))[ne]


def test_hit_points_are_merged_not_grown_by_rescans() -> None:
    grid = GridSpec(6, 6)
    m = OccupancyMap(grid, 6.0, clearance=0.3)
    scan = _scan_circle(grid, grid.cell_center(1, 1), np.array([4.0, 4.0]), 0.8)
    m.integrate(scan)
    n = len(m.hit_points())
    assert n > 0
    m.integrate(scan)
    assert len(m.hit_points()) == n


def test_blocked_paths_steer_the_planner_round_an_obstacle() -> None:
    from trailblaze.policy.explorers.classical import bfs_distance

    grid = GridSpec(5, 6)
    # A thin cylinder on the border of (2, 2) and (2, 3): both centres are 0.3 m from its
    # surface, so with 0.35 m clearance no path may touch either centre.
    scan = _scan_circle(grid, grid.cell_center(2, 0), np.array([3.0, 2.5]), 0.2)
    m = OccupancyMap(grid, 6.0, clearance=0.35)
    m.integrate(scan)
    m.mark_free(np.argwhere(np.ones(grid.shape, bool)))
    assert m.east_blocked[2, 2] and m.east_blocked[2, 1] and not m.east_blocked[0, 1]
    assert not m.north_blocked[3, 1]
    free = m.state == FREE
    goal = np.zeros(grid.shape, bool)
    goal[2, 5] = True
    plain = bfs_distance(free, goal)
    careful = bfs_distance(free, goal, edges=(m.east_blocked, m.north_blocked))
    assert plain[2, 1] == careful[2, 1] == 4  # same length, another way
    assert plain[2, 2] == 3 and careful[2, 2] == -1  # nothing may pass that centre
    view = AgentView(m, (2, 1), np.zeros(grid.shape, np.int32))
    assert view.edges is not None
    first = int(np.argmax([careful[2 + di, 1 + dj] == 3 if (di, dj) != (0, 0) else False
                           for di in (-1, 0, 1) for dj in (-1, 0, 1)]))
    assert first in (action_index(1, 1), action_index(-1, 1))  # round, not through


def test_diagonal_second_leg_is_judged_again_from_the_corner() -> None:
    """The start cell's LiDAR cannot see the back of a cylinder beside the corner: the
    diagonal looks clear from there; after a scan from the corner cell its second leg is not
    (the footprint at the target cell would overlap the cylinder)."""
    from trailblaze.policy.mapping.clearance import leg_clear

    grid = GridSpec(6, 6)
    c, r = np.array([1.6, 1.5]), 1.0  # (like nominal seed 1, decision 263)
    start, corner, target = (1, 3), (2, 3), (2, 2)
    m = OccupancyMap(grid, 6.0, clearance=(0.40, 0.22))
    m.integrate(_scan_circle(grid, grid.cell_center(*start), c, r, beams=360))
    m.mark_free(np.array([corner, target]))
    nw = action_index(1, -1)
    assert clear_moves(m, start)[nw] and route(m, start, nw) == [corner, target]
    assert leg_clear(m, corner, target)  # on what the start cell saw
    # The body at the target's centre does overlap the cylinder.
    x, y = grid.cell_center(*target)
    nearest = np.clip(c, [x - 0.40, y - 0.22], [x + 0.40, y + 0.22])
    assert np.hypot(*(nearest - c)) < r
    m.integrate(_scan_circle(grid, grid.cell_center(*corner), c, r, beams=360))
    assert not leg_clear(m, corner, target)
    assert leg_clear(m, corner, start)  # the way back stays open


def test_merged_hit_set_and_window_match_a_full_recount() -> None:
    """The incremental merge keeps what ``np.unique(np.round(all, 2))`` would, and
    ``hits_near`` what a filter over every point would."""
    rng = np.random.default_rng(7)
    m = OccupancyMap(GridSpec(20, 20), 6.0, clearance=0.3)
    seen = []
    for _ in range(6):
        chunk = rng.uniform(-1.0, 21.0, (300, 2))
        chunk[:100] = np.round(chunk[:100], 1)  # repeats within and across chunks
        seen.append(chunk)
        m._hit_chunks.append(chunk)
        pts = m.hit_points()
        want = np.unique(np.round(np.concatenate(seen), 2), axis=0)
        assert len(pts) == len(want) < 6 * 300
        np.testing.assert_array_equal(pts, want)  # the same floats, in (x, y) order
        for c in rng.uniform(0.0, 20.0, (20, 2)):
            near = m.hits_near(c, 1.85)
            brute = pts[np.all(np.abs(pts - c) <= 1.85, axis=1)]
            np.testing.assert_array_equal(near, brute)
