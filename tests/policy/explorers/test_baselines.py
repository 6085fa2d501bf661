"""The literature baselines (policy.explorers.utility, policy.explorers.mmpf)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trailblaze.policy.explorers.classical import FrontierExplorer, bfs_distance
from trailblaze.policy.explorers.mmpf import MMPFExplorer, cluster_centres, clusters
from trailblaze.policy.explorers.registry import BASELINES, EXPLORER_NAMES, make_explorer
from trailblaze.policy.explorers.utility import UtilityFrontierExplorer, unknown_within
from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
from trailblaze.policy.mapping.grid import FREE
from trailblaze.policy.mapping.worlds import WorldConfig, generate_world

NEW = ("utility", "mmpf")


def _small_connected_world(seed: int):
    cfg = WorldConfig(rows=14, cols=14, circles=6, radius=(0.5, 1.5))
    rng = np.random.default_rng(seed)
    while True:  # every free cell reachable, so full coverage is possible
        w = generate_world(rng, cfg)
        if np.count_nonzero(w.largest_region()) == w.n_free:
            return w


def _env(**kw) -> GridExploreEnv:
    base = dict(world=WorldConfig(rows=14, cols=14), lidar_range=3.0, max_frontiers=64,
                max_steps=400, target_coverage=1.0, terminate_on_coverage=False)
    return GridExploreEnv(GridEnvConfig(**{**base, **kw}))


def _episode(name: str, seed: int, steps: int = 400, **params) -> tuple[list[int], list[float]]:
    env = _env(max_steps=steps)
    env.reset(seed=seed, options={"world": _small_connected_world(seed)})
    ex = make_explorer(name, **params)
    ex.reset(np.random.default_rng(seed))
    actions, cov = [], []
    for _ in range(steps):
        view = env.view()
        a = ex.act(view)
        feas = view.context.feasible.copy()
        feas[4] = False
        if feas.any():  # a feasible non-null move exists: the proposal is feasible
            assert view.context.feasible[a], (name, env.steps)
        _, _, _, _, info = env.step(a)
        assert not info["intervened"]
        actions.append(a)
        cov.append(info["coverage"])
    return actions, cov


def test_registered_everywhere() -> None:
    for n in NEW:
        assert n in BASELINES and n in EXPLORER_NAMES
    assert isinstance(make_explorer("utility", lam=0.0, greedy=True), UtilityFrontierExplorer)
    assert isinstance(make_explorer("mmpf"), MMPFExplorer)
    with pytest.raises(ValueError):
        make_explorer("utility", lam=-1.0)


@pytest.mark.parametrize("name", NEW)
def test_feasible_and_explores_a_small_world_fully(name: str) -> None:
    for seed in (1, 2):
        _, cov = _episode(name, seed)
        assert cov[-1] == 1.0, (name, seed)
        assert next(t for t, c in enumerate(cov) if c >= 1.0) < 300


@pytest.mark.parametrize("name", NEW)
def test_deterministic_for_a_seed(name: str) -> None:
    assert _episode(name, 3, 120) == _episode(name, 3, 120)


@settings(max_examples=60, deadline=None)
@given(rows=st.integers(1, 12), cols=st.integers(1, 12), seed=st.integers(0, 2**31 - 1),
       radius=st.sampled_from([0.0, 1.0, 1.5, 2.3, 3.0, 5.0]))
def test_information_gain_equals_brute_force(rows, cols, seed, radius) -> None:
    unknown = np.random.default_rng(seed).random((rows, cols)) < 0.4
    ref = np.zeros((rows, cols), np.int32)
    for i in range(rows):
        for j in range(cols):
            for a in range(rows):
                for b in range(cols):
                    if unknown[a, b] and (a - i) ** 2 + (b - j) ** 2 <= radius**2:
                        ref[i, j] += 1
    assert np.array_equal(unknown_within(unknown, radius), ref)


def test_utility_lambda_zero_picks_a_nearest_frontier() -> None:
    env = GridExploreEnv(GridEnvConfig(terminate_on_coverage=False, max_steps=200))
    for seed in (0, 1):
        env.reset(seed=seed)
        ex = UtilityFrontierExplorer(lam=0.0)
        for _ in range(120):
            view = env.view()
            ctx = view.context
            goal = ctx.frontier & (view.visits == 0)
            if goal.any():
                d = bfs_distance(ctx.state == FREE, goal, view.cell, view.edges)[view.cell]
                g = ex.goal(view)
                assert g is not None and g[1] == d
                assert goal[g[0]]
            env.step(FrontierExplorer().act(view))


def test_utility_prefers_the_frontier_with_more_unknown_when_lambda_is_large() -> None:
    env = GridExploreEnv(GridEnvConfig(terminate_on_coverage=False, max_steps=50))
    env.reset(seed=5)
    for _ in range(10):
        env.step(FrontierExplorer().act(env.view()))
    view = env.view()
    (cell0, _), (cell1, _) = UtilityFrontierExplorer(0.0).goal(view), \
        UtilityFrontierExplorer(50.0).goal(view)
    gain = unknown_within(view.context.state == -1, 5.0)
    assert gain[cell1] >= gain[cell0]


def test_mmpf_clusters_by_hand() -> None:
    cells = np.array([[0, 0], [0, 2], [5, 5], [5, 6], [9, 9]])
    labels = clusters(cells, 3)  # L1 < 3 links (0,0)-(0,2) and (5,5)-(5,6)
    assert labels[0] == labels[1] and labels[2] == labels[3]
    assert len(set(labels.tolist())) == 3
    centres, size = cluster_centres(cells, labels)
    assert sorted(size.tolist()) == [1, 2, 2]
    assert [0, 0] in centres.tolist() and [5, 5] in centres.tolist()  # first on ties


def test_utility_leaves_a_cell_whose_planning_paths_are_all_blocked() -> None:
    """With body clearance, a cell's every path out can be blocked for planning while the
    filter still lets the robot leave it (physics nominal, planar, seed 15: ``utility`` took
    the null move there for 100 decisions and the run ended stuck at 0.46). Paths then start
    at the neighbours the filter allows."""
    from types import SimpleNamespace

    from trailblaze.policy.explorers.base import AgentView
    from trailblaze.policy.graph.paper import MapContext
    from trailblaze.policy.mapping.actions import ACTIONS, NULL_ACTION, action_index

    state = np.zeros((5, 8), dtype=np.int8)
    state[:, 6:] = -1  # unknown on the east: frontier cells in column 5
    cell = (2, 1)
    east = np.zeros(state.shape, dtype=bool)
    north = np.zeros(state.shape, dtype=bool)
    east[2, 0:2] = True  # (2,0)-(2,1) and (2,1)-(2,2) blocked for planning
    north[1:3, 1] = True  # (1,1)-(2,1) and (2,1)-(3,1) blocked
    move_ok = np.zeros(9, dtype=bool)
    move_ok[[NULL_ACTION, action_index(0, 1)]] = True  # the filter still allows east
    ctx = MapContext.build(state, cell, move_ok=move_ok)
    grid = SimpleNamespace(resolution=1.0)
    occ = SimpleNamespace(clearance=0.3, east_blocked=east, north_blocked=north, grid=grid)
    view = AgentView(map=occ, cell=cell, visits=np.zeros(state.shape, np.int32), _ctx=ctx)
    a = UtilityFrontierExplorer().act(view)
    assert a == action_index(0, 1) and ctx.feasible[a]
    goal, d = UtilityFrontierExplorer().goal(view)
    assert goal[1] == 5 and d >= 4  # the frontier column, via the allowed first move
    assert tuple(ACTIONS[a]) == (0, 1)
