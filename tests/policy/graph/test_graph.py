"""The exploration graph observation (policy.graph.paper): nodes, features, edges, cap, PyG form."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trailblaze.policy.graph.paper import (
    AGENT,
    BLOCKED,
    FRONTIER,
    TRAVERSABLE,
    GraphBuilder,
    MapContext,
    to_pyg,
)
from trailblaze.policy.mapping.actions import ACTIONS, NULL_ACTION
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN
from trailblaze.policy.mapping.safety_filter import feasible_actions

SETTINGS = settings(max_examples=40, deadline=None)


def brute_frontier(state):
    rows, cols = state.shape
    out = np.zeros(state.shape, bool)
    for i, j in np.argwhere(state == FREE):
        win = state[max(i - 1, 0) : i + 2, max(j - 1, 0) : j + 2]
        out[i, j] = bool(np.any(win == UNKNOWN))
    return out


def brute_counts(state, frontier, k, i, j):
    rows, cols = state.shape
    c = np.zeros(4)
    for a in range(i - k, i + k + 1):
        for b in range(j - k, j + k + 1):
            if not (0 <= a < rows and 0 <= b < cols):
                c[2] += 1
            else:
                c[{FREE: 0, UNKNOWN: 1, OCCUPIED: 2}[int(state[a, b])]] += 1
                c[3] += frontier[a, b]
    return c / (2 * k + 1) ** 2


@st.composite
def maps(draw):
    rows = draw(st.integers(2, 14))
    cols = draw(st.integers(2, 14))
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    p = rng.dirichlet(np.ones(3))
    state = rng.choice(np.array([UNKNOWN, FREE, OCCUPIED], np.int8), (rows, cols), p=p)
    cell = (int(rng.integers(rows)), int(rng.integers(cols)))
    state[cell] = FREE
    return state, cell


def expected_frontiers(state, cell, cap):
    """Frontier cells kept under the cap (nearest, ties row-major), in row-major order."""
    fc = np.argwhere(brute_frontier(state))  # argwhere is row-major
    d2 = [(i - cell[0]) ** 2 + (j - cell[1]) ** 2 for i, j in fc]
    order = sorted(range(len(fc)), key=lambda n: (d2[n], n))[:cap]
    return fc[sorted(order)]


def check_observation(obs, state, cell, k, cap):
    builder_nodes = 9 + cap
    front = brute_frontier(state)
    kept = expected_frontiers(state, cell, cap)
    nf = len(kept)
    feas = feasible_actions(state, cell)
    x = obs["x"]
    assert x.shape == (builder_nodes, 8) and x.dtype == np.float32
    # Masks.
    assert obs["node_mask"].tolist() == [1.0] * (9 + nf) + [0.0] * (cap - nf)
    assert obs["edge_mask"].tolist() == [1.0] * (72 + nf) + [0.0] * (cap - nf)
    assert np.array_equal(obs["action_mask"], feas.astype(np.float32))
    # Waypoint node k is action k: class and the window counts around cell + move k.
    for a in range(9):
        cls = AGENT if a == NULL_ACTION else (TRAVERSABLE if feas[a] else BLOCKED)
        onehot = np.zeros(4)
        onehot[cls] = 1
        assert np.array_equal(x[a, :4], onehot), a
        i, j = cell[0] + ACTIONS[a][0], cell[1] + ACTIONS[a][1]
        assert np.allclose(x[a, 4:], brute_counts(state, front, k, i, j), atol=1e-6), a
    # Frontier nodes, in kept row-major order.
    for n, (i, j) in enumerate(kept):
        assert np.array_equal(x[9 + n, :4], [0, 0, 0, 1])
        assert FRONTIER == 3
        assert np.allclose(x[9 + n, 4:], brute_counts(state, front, k, i, j), atol=1e-6)
    assert not x[9 + nf :].any()
    # Waypoint edges: every ordered pair of distinct waypoints, both directions, true lengths.
    ei, ea = obs["edge_index"], obs["edge_attr"][:, 0]
    wp = {(int(s), int(d)): float(ea[e]) for e, (s, d) in enumerate(ei[:, :72].T)}
    assert len(wp) == 72
    for a in range(9):
        for b in range(9):
            if a != b:
                assert wp[(a, b)] == pytest.approx(np.linalg.norm(ACTIONS[a] - ACTIONS[b]))
                assert (b, a) in wp
    # Frontier edges: exactly one outgoing edge per frontier, to its nearest waypoint.
    fe = ei[:, 72 : 72 + nf]
    assert sorted(fe[0].tolist()) == list(range(9, 9 + nf))
    assert np.all(ei[0, :72] < 9) and np.all(ei[1, :72] < 9)
    for e in range(nf):
        src, dst = int(fe[0, e]), int(fe[1, e])
        i, j = kept[src - 9]
        way = np.array(cell) + ACTIONS
        d = np.hypot(way[:, 0] - i, way[:, 1] - j)
        assert dst == int(np.argmin(d)) and np.sum(np.isclose(d, d.min())) == 1
        assert ea[72 + e] == pytest.approx(d.min())
    # No edge leaves a frontier except that one; no edge ends at a frontier.
    live = ei[:, : 72 + nf]
    assert np.all(live[1] < 9)
    return kept


@SETTINGS
@given(m=maps(), k=st.sampled_from([1, 3]))
def test_graph_matches_brute_force(m, k) -> None:
    state, cell = m
    builder = GraphBuilder(max_frontiers=400, k=k)
    obs = builder.build(MapContext.build(state, cell, k))
    check_observation(obs, state, cell, k, 400)


@SETTINGS
@given(m=maps(), cap=st.integers(1, 6))
def test_cap_keeps_nearest_frontiers(m, cap) -> None:
    state, cell = m
    obs = GraphBuilder(max_frontiers=cap, k=2).build(MapContext.build(state, cell, 2))
    kept = check_observation(obs, state, cell, 2, cap)
    all_f = np.argwhere(brute_frontier(state))
    assert len(kept) == min(cap, len(all_f))
    if len(all_f) > cap:
        d_kept = max(np.hypot(*(np.array(c) - cell)) for c in kept)
        kept_set = {tuple(c) for c in kept}
        d_drop = min(np.hypot(*(c - np.array(cell))) for c in all_f if tuple(c) not in kept_set)
        assert d_kept <= d_drop


def test_frontier_on_a_waypoint_gets_a_zero_edge() -> None:
    state = np.full((5, 5), FREE, np.int8)
    state[:, 4] = UNKNOWN  # column 3 is all frontier
    cell = (2, 2)
    obs = GraphBuilder(16, 3).build(MapContext.build(state, cell, 3))
    kept = check_observation(obs, state, cell, 3, 16)
    assert [tuple(c) for c in kept] == [(i, 3) for i in range(5)]
    # (0,3) -> waypoint (1,3) = action 2 at distance 1; (1,3), (2,3), (3,3) are waypoints 2,
    # 5, 8 themselves (distance 0); (4,3) -> waypoint (3,3) = action 8 at distance 1.
    assert obs["edge_index"][1, 72:77].tolist() == [2, 2, 5, 8, 8]
    assert np.allclose(obs["edge_attr"][72:77, 0], [1, 0, 0, 0, 1])


def test_to_pyg_drops_padding() -> None:
    pytest.importorskip("torch_geometric")
    rng = np.random.default_rng(5)
    state = rng.choice(np.array([UNKNOWN, FREE, OCCUPIED], np.int8), (10, 10))
    state[4, 4] = FREE
    builder = GraphBuilder(64, 3)
    obs = builder.build(MapContext.build(state, (4, 4), 3))
    nf = len(expected_frontiers(state, (4, 4), 64))
    data = to_pyg(obs)
    assert tuple(data.x.shape) == (9 + nf, 8)
    assert tuple(data.edge_index.shape) == (2, 72 + nf)
    assert tuple(data.edge_attr.shape) == (72 + nf, 1)
    assert int(data.edge_index.max()) < 9 + nf
    assert np.allclose(data.x.numpy(), obs["x"][: 9 + nf])


def test_builder_rejects_zero_cap() -> None:
    with pytest.raises(ValueError):
        GraphBuilder(0)
