"""Frontiers, coverage, the window counts Gamma and the potential Phi (policy.mapping.frontiers)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from trailblaze.policy.mapping.frontiers import WindowCounts, coverage, frontier_mask, potential
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN

SETTINGS = settings(max_examples=50, deadline=None)


@st.composite
def tri_state(draw, max_side=12):
    rows = draw(st.integers(1, max_side))
    cols = draw(st.integers(1, max_side))
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    p = rng.dirichlet(np.ones(3))
    state = rng.choice(np.array([UNKNOWN, FREE, OCCUPIED], np.int8), size=(rows, cols), p=p)
    return state, rng


def brute_frontier(state):
    rows, cols = state.shape
    out = np.zeros(state.shape, bool)
    for i in range(rows):
        for j in range(cols):
            if state[i, j] != FREE:
                continue
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    a, b = i + di, j + dj
                    if (di or dj) and 0 <= a < rows and 0 <= b < cols and state[a, b] == UNKNOWN:
                        out[i, j] = True
    return out


def brute_counts(state, frontier, k, i, j):
    """(free, unknown, occupied, frontier) in the window around (i, j); outside = occupied."""
    rows, cols = state.shape
    c = np.zeros(4, int)
    for a in range(i - k, i + k + 1):
        for b in range(j - k, j + k + 1):
            if not (0 <= a < rows and 0 <= b < cols):
                c[2] += 1
                continue
            s = state[a, b]
            c[0] += s == FREE
            c[1] += s == UNKNOWN
            c[2] += s == OCCUPIED
            c[3] += frontier[a, b]
    return c


def all_cells_with_ring(shape):
    rows, cols = shape
    ii, jj = np.meshgrid(np.arange(-1, rows + 1), np.arange(-1, cols + 1), indexing="ij")
    return np.stack([ii.ravel(), jj.ravel()], 1)


@SETTINGS
@given(m=tri_state())
def test_frontier_mask_is_free_cells_next_to_unknown(m) -> None:
    state, _ = m
    assert np.array_equal(frontier_mask(state), brute_frontier(state))


def test_map_border_is_not_a_frontier() -> None:
    state = np.full((3, 3), FREE, np.int8)
    assert not frontier_mask(state).any()
    state[0, 0] = UNKNOWN
    want = np.zeros((3, 3), bool)
    want[0, 1] = want[1, 0] = want[1, 1] = True
    assert np.array_equal(frontier_mask(state), want)


@SETTINGS
@given(m=tri_state(), data=st.data())
def test_region_refresh_equals_full_recompute(m, data) -> None:
    state, _ = m
    rows, cols = state.shape
    a0 = data.draw(st.integers(0, rows - 1))
    a1 = data.draw(st.integers(a0 + 1, rows))
    b0 = data.draw(st.integers(0, cols - 1))
    b1 = data.draw(st.integers(b0 + 1, cols))
    part = frontier_mask(state[a0:a1, b0:b1], state, (a0, b0))
    assert np.array_equal(part, frontier_mask(state)[a0:a1, b0:b1])


@SETTINGS
@given(m=tri_state(), k=st.integers(1, 3))
def test_window_counts_equal_brute_force(m, k) -> None:
    state, _ = m
    wc = WindowCounts(state, k)
    front = brute_frontier(state)
    assert np.array_equal(wc.frontier, front)
    cells = all_cells_with_ring(state.shape)
    got = wc.counts(cells)
    want = np.array([brute_counts(state, front, k, i, j) for i, j in cells])
    assert np.array_equal(got, want)
    assert np.all(got[:, 3] <= got[:, 0])  # frontier cells are free cells
    assert np.all(got[:, :3].sum(axis=1) == (2 * k + 1) ** 2)
    # counts_around is the 3 x 3 block in action order.
    rows, cols = state.shape
    for i, j in [(0, 0), (rows - 1, cols - 1), (rows // 2, cols // 2)]:
        block = np.array([(i + di, j + dj) for di in (-1, 0, 1) for dj in (-1, 0, 1)])
        assert np.array_equal(wc.counts_around((i, j)), wc.counts(block))


@SETTINGS
@given(m=tri_state(), k=st.integers(1, 3), n=st.integers(1, 6), data=st.data())
def test_incremental_updates_equal_fresh_counts(m, k, n, data) -> None:
    state, rng = m
    state = state.copy()
    rows, cols = state.shape
    wc = WindowCounts(state, k)
    for _ in range(n):
        i0 = data.draw(st.integers(0, rows - 1))
        i1 = data.draw(st.integers(i0 + 1, min(rows, i0 + 5)))
        j0 = data.draw(st.integers(0, cols - 1))
        j1 = data.draw(st.integers(j0 + 1, min(cols, j0 + 5)))
        state[i0:i1, j0:j1] = rng.choice(
            np.array([UNKNOWN, FREE, OCCUPIED], np.int8), size=(i1 - i0, j1 - j0))
        wc.update(state, (i0, i1, j0, j1))
    fresh = WindowCounts(state, k)
    assert np.array_equal(wc.frontier, fresh.frontier)
    assert np.array_equal(wc.frontier, brute_frontier(state))
    cells = all_cells_with_ring(state.shape)
    assert np.array_equal(wc.counts(cells), fresh.counts(cells))


@SETTINGS
@given(m=tri_state(), seed=st.integers(0, 1000))
def test_coverage_in_unit_interval_and_brute_force(m, seed) -> None:
    state, _ = m
    gt = np.random.default_rng(seed).random(state.shape) < 0.3
    rho = coverage(state, gt)
    assert 0.0 <= rho <= 1.0
    n = np.count_nonzero(~gt)
    want = 1.0 if n == 0 else sum(
        1 for i, j in np.argwhere(~gt) if state[i, j] == FREE) / n
    assert rho == want


def test_coverage_ignores_cells_free_on_map_but_occupied_in_truth() -> None:
    gt = np.array([[False, True]])
    assert coverage(np.array([[FREE, FREE]], np.int8), gt) == 1.0
    assert coverage(np.array([[UNKNOWN, FREE]], np.int8), gt) == 0.0


@SETTINGS
@given(m=tri_state(), data=st.data())
def test_potential_equals_brute_force(m, data) -> None:
    state, _ = m
    rows, cols = state.shape
    agent = (data.draw(st.integers(0, rows - 1)), data.draw(st.integers(0, cols - 1)))
    wc = WindowCounts(state, 3)
    fc = np.argwhere(wc.frontier)
    unk = wc.counts(fc)[:, 1] if len(fc) else np.zeros(0)
    got = potential(fc, unk, agent)
    want = 0.0
    for (i, j), u in zip(fc, unk, strict=True):
        d = max(np.hypot(i - agent[0], j - agent[1]), 1.0)
        want = max(want, u / d)
    assert np.isclose(got, want, rtol=1e-12, atol=0)


def test_potential_floor_by_hand() -> None:
    fc = np.array([[2, 2], [2, 5]])
    assert potential(fc, np.array([4, 9]), (2, 2)) == 4.0  # 4/1 (floored) beats 9/3
    assert potential(fc, np.array([2, 9]), (2, 2)) == 3.0
    assert potential(np.zeros((0, 2), int), np.zeros(0), (0, 0)) == 0.0
