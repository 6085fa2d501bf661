"""Scan integration into the occupancy map and the grid LiDAR (policy.mapping)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN, GridSpec
from trailblaze.policy.mapping.grid_lidar import GridLidar
from trailblaze.policy.mapping.occupancy import OccupancyMap, Scan

SETTINGS = settings(max_examples=25, deadline=None)


@st.composite
def grid_worlds(draw, max_side=14):
    rows = draw(st.integers(3, max_side))
    cols = draw(st.integers(3, max_side))
    res = draw(st.sampled_from([1.0, 0.5]))
    ox = draw(st.sampled_from([0.0, -2.5, 3.25]))
    oy = draw(st.sampled_from([0.0, 1.5, -0.75]))
    seed = draw(st.integers(0, 2**31 - 1))
    density = draw(st.sampled_from([0.1, 0.25, 0.4]))
    rng = np.random.default_rng(seed)
    occ = rng.random((rows, cols)) < density
    free = np.argwhere(~occ)
    if len(free) == 0:
        occ[0, 0] = False
        free = np.array([[0, 0]])
    return GridSpec(rows, cols, res, (ox, oy)), occ, free, rng


def brute_ranges(occ: np.ndarray, grid: GridSpec, origin, angles, max_range, h=1e-3):
    """Fine-step march, then bisection inside the first blocked step (outside = wall)."""

    def blocked(x, y):
        ij = grid.world_to_cell(np.stack([x, y], -1))
        i, j = ij[..., 0], ij[..., 1]
        inside = grid.contains(i, j)
        out = ~inside
        out[inside] = occ[i[inside], j[inside]]
        return out

    t = np.arange(0.0, max_range + h, h)
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    hit = blocked(origin[0] + t * c, origin[1] + t * s)  # (beams, steps)
    any_hit = hit.any(axis=1)
    k = np.argmax(hit, axis=1)
    lo, hi = t[np.maximum(k - 1, 0)], t[k]
    c, s = c[:, 0], s[:, 0]
    for _ in range(30):  # the first blocked step brackets the entry: bisect all beams at once
        mid = 0.5 * (lo + hi)
        b = blocked(origin[0] + mid * c, origin[1] + mid * s)
        hi = np.where(b, mid, hi)
        lo = np.where(b, lo, mid)
    return np.where(any_hit, np.minimum(hi, max_range), max_range)


@SETTINGS
@given(w=grid_worlds(), max_range=st.sampled_from([2.0, 3.5, 5.0]))
def test_lidar_matches_brute_force_ray_march(w, max_range) -> None:
    grid, occ, free, rng = w
    lidar = GridLidar(max_range, beams=360)
    i, j = free[rng.integers(len(free))]
    origin = grid.cell_center(i, j)
    scan = lidar.scan(occ, grid, origin)
    deg = np.rint(np.degrees(scan.angles)).astype(int)
    keep = deg % 45 != 0  # exact-corner grazing beams are a documented either-way case
    want = brute_ranges(occ, grid, origin, scan.angles[keep], max_range)
    got = np.asarray(scan.ranges)[keep]
    assert np.allclose(got, want, atol=1e-3), (
        np.degrees(scan.angles[keep][np.abs(got - want) > 1e-3]), got[np.abs(got - want) > 1e-3],
        want[np.abs(got - want) > 1e-3])


def test_lidar_known_ranges_by_hand() -> None:
    grid = GridSpec(5, 5)
    occ = np.zeros((5, 5), bool)
    occ[2, 4] = True  # east of the centre cell, two cells away
    scan = GridLidar(10.0, beams=4).scan(occ, grid, grid.cell_center(2, 2))
    # beams at 0, 90, 180, 270 degrees: obstacle face at x=4 -> 1.5; walls at 2.5 elsewhere.
    assert np.allclose(scan.ranges, [1.5, 2.5, 2.5, 2.5])
    assert np.all(scan.hits)


def test_miss_reports_max_range() -> None:
    grid = GridSpec(30, 30, 1.0, (-4.0, 7.0))
    occ = np.zeros((30, 30), bool)
    scan = GridLidar(3.0, beams=90).scan(occ, grid, grid.cell_center(15, 15))
    assert np.all(np.asarray(scan.ranges) == 3.0)
    assert not scan.hits.any()
    # An obstacle just beyond the range is still a miss; at the range boundary it is a hit.
    occ[15, 19] = True  # face at 3.5 m east
    scan = GridLidar(3.0, beams=4).scan(occ, grid, grid.cell_center(15, 15))
    assert scan.ranges[0] == 3.0
    scan = GridLidar(4.0, beams=4).scan(occ, grid, grid.cell_center(15, 15))
    assert scan.ranges[0] == pytest.approx(3.5)


def _integrate_all(grid, occ, cells, lidar):
    m = OccupancyMap(grid, lidar.max_range + 1)
    for i, j in cells:
        before = m.state.copy()
        n_d = m.integrate(lidar.scan(occ, grid, grid.cell_center(i, j)))
        yield m, before, n_d, (i, j)


@SETTINGS
@given(w=grid_worlds(), max_range=st.sampled_from([1.5, 3.0, 5.0]), n=st.integers(1, 6))
def test_scans_agree_with_ground_truth(w, max_range, n) -> None:
    grid, occ, free, rng = w
    lidar = GridLidar(max_range, beams=360)
    cells = free[rng.integers(len(free), size=n)]
    for m, before, n_d, cell in _integrate_all(grid, occ, cells, lidar):
        assert not np.any(m.free & occ), "a ground-truth obstacle was marked free"
        assert not np.any(m.occupied & ~occ), "a ground-truth free cell was marked occupied"
        assert m.state[cell] == FREE, "the agent's own cell must be free"
        changed = before != m.state
        assert n_d == int(np.count_nonzero((before == UNKNOWN) & (m.state != UNKNOWN)))
        # Known cells never go back to unknown; free never becomes occupied.
        assert not np.any((before != UNKNOWN) & (m.state == UNKNOWN))
        assert not np.any((before == FREE) & (m.state == OCCUPIED))
        i0, i1, j0, j1 = m.dirty
        rr, cc = np.nonzero(changed)
        assert np.all((rr >= i0) & (rr < i1) & (cc >= j0) & (cc < j1)), "dirty box misses a change"
        assert 0 <= i0 <= i1 <= grid.rows and 0 <= j0 <= j1 <= grid.cols


@SETTINGS
@given(w=grid_worlds(), max_range=st.sampled_from([2.0, 5.0]))
def test_same_scan_twice_discovers_nothing(w, max_range) -> None:
    grid, occ, free, rng = w
    i, j = free[rng.integers(len(free))]
    scan = GridLidar(max_range).scan(occ, grid, grid.cell_center(i, j))
    m = OccupancyMap(grid, max_range + 1)
    first = m.integrate(scan)
    state = m.state.copy()
    assert first == m.known_count() > 0
    assert m.integrate(scan) == 0
    assert np.array_equal(m.state, state)


def test_free_up_to_hit_occupied_at_hit_by_hand() -> None:
    grid = GridSpec(1, 8)
    occ = np.zeros((1, 8), bool)
    occ[0, 5] = True
    m = OccupancyMap(grid, 10.0)
    n_d = m.integrate(GridLidar(10.0, beams=360).scan(occ, grid, grid.cell_center(0, 1)))
    assert m.state.tolist() == [[FREE, FREE, FREE, FREE, FREE, OCCUPIED, UNKNOWN, UNKNOWN]]
    assert n_d == 6


def test_range_limits_what_becomes_free() -> None:
    grid = GridSpec(1, 10)
    occ = np.zeros((1, 10), bool)
    m = OccupancyMap(grid, 2.0)
    m.integrate(GridLidar(2.0, beams=360).scan(occ, grid, grid.cell_center(0, 0)))
    # centres at 0, 1, 2 m: 2 m is not nearer than the 2 m miss range.
    assert m.state.tolist() == [[FREE, FREE] + [UNKNOWN] * 8]


def test_free_evidence_wins_over_a_hit() -> None:
    grid = GridSpec(1, 5)
    m = OccupancyMap(grid, 5.0)
    origin = grid.cell_center(0, 0)
    # A beam that hits in cell 2, then a scan whose beam passes cell 2's centre.
    m.integrate(Scan(origin, np.array([0.0]), np.array([1.8]), 5.0))
    assert m.state[0, 2] == OCCUPIED and m.state[0, 1] == FREE
    m.integrate(Scan(origin, np.array([0.0]), np.array([2.8]), 5.0))
    assert m.state[0, 2] == FREE and m.state[0, 3] == OCCUPIED
    m.integrate(Scan(origin, np.array([0.0]), np.array([1.8]), 5.0))
    assert m.state[0, 2] == FREE


def test_scan_rejects_bad_input() -> None:
    with pytest.raises(ValueError):
        Scan(np.zeros(2), np.zeros(3), np.zeros(2), 5.0)
    with pytest.raises(ValueError):
        Scan(np.zeros(2), np.zeros(3), np.zeros(3), 0.0)
    with pytest.raises(ValueError):
        GridLidar(-1.0)


def test_sparse_beams_never_mark_an_obstacle_free() -> None:
    grid = GridSpec(3, 3)
    occ = np.zeros((3, 3), bool)
    occ[1, 2] = True
    m = OccupancyMap(grid, 6.0)
    m.integrate(GridLidar(5.0, beams=8).scan(occ, grid, grid.cell_center(0, 0)))
    assert m.state[1, 2] != FREE
