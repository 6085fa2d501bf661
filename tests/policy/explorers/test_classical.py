"""Classical explorers (policy.explorers.classical): nearest frontier, random, their BFS."""

from __future__ import annotations

from collections import deque

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from trailblaze.policy.explorers.classical import FrontierExplorer, RandomExplorer, bfs_distance
from trailblaze.policy.explorers.registry import make_explorer
from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
from trailblaze.policy.mapping.actions import ACTIONS, NULL_ACTION
from trailblaze.policy.mapping.grid import GridSpec
from trailblaze.policy.mapping.safety_filter import feasible_actions
from trailblaze.policy.mapping.worlds import WorldConfig, generate_world, world_from_obstacles


def brute_bfs(free, goal):
    rows, cols = free.shape
    dist = np.full(free.shape, -1, np.int32)
    q = deque()
    for i, j in np.argwhere(goal & free):
        dist[i, j] = 0
        q.append((i, j))

    def ok(i, j):
        return 0 <= i < rows and 0 <= j < cols and free[i, j]

    while q:
        i, j = q.popleft()
        for di, dj in ACTIONS:
            a, b = i + di, j + dj
            if (di == 0 and dj == 0) or not ok(a, b) or dist[a, b] >= 0:
                continue
            if di and dj and not (ok(i + di, j) or ok(i, j + dj)):
                continue
            dist[a, b] = dist[i, j] + 1
            q.append((a, b))
    return dist


@settings(max_examples=80, deadline=None)
@given(rows=st.integers(1, 12), cols=st.integers(1, 12), seed=st.integers(0, 2**31 - 1),
       p=st.sampled_from([0.5, 0.7, 0.9]))
def test_bfs_distance_equals_brute_force(rows, cols, seed, p) -> None:
    rng = np.random.default_rng(seed)
    free = rng.random((rows, cols)) < p
    goal = rng.random((rows, cols)) < 0.1
    assert np.array_equal(bfs_distance(free, goal), brute_bfs(free, goal))
    cells = np.argwhere(free)
    if len(cells):
        c = tuple(cells[rng.integers(len(cells))])
        assert bfs_distance(free, goal, stop_at=c)[c] == brute_bfs(free, goal)[c]


def test_bfs_corner_rule_by_hand() -> None:
    free = np.array([[1, 0], [0, 1]], bool)  # diagonal only: not connected
    goal = np.zeros((2, 2), bool)
    goal[0, 0] = True
    assert bfs_distance(free, goal).tolist() == [[0, -1], [-1, -1]]
    free[0, 1] = True  # one orthogonal neighbour free: the diagonal is one move
    assert bfs_distance(free, goal).tolist() == [[0, 1], [-1, 1]]


def _small_connected_world(seed: int):
    cfg = WorldConfig(rows=14, cols=14, circles=6, radius=(0.5, 1.5))
    rng = np.random.default_rng(seed)
    while True:  # a world without unreachable pockets, so full coverage is possible
        w = generate_world(rng, cfg)
        if np.count_nonzero(w.largest_region()) == w.n_free:
            return w


def _run(env, explorer, steps):
    infos = []
    for _ in range(steps):
        view = env.view()
        a = explorer.act(view)
        feas = feasible_actions(view.map.state, view.cell)
        _, _, term, trunc, info = env.step(a)
        infos.append((a, feas, info))
        if term or trunc:
            break
    return infos


def _env(**kw):
    base = dict(world=WorldConfig(rows=14, cols=14), lidar_range=3.0, lidar_beams=360,
                max_frontiers=64, max_steps=600, target_coverage=0.95)
    return GridExploreEnv(GridEnvConfig(**{**base, **kw}))


def test_frontier_explorer_covers_a_small_world_without_interventions() -> None:
    for seed in (1, 2):
        world = _small_connected_world(seed)
        env = _env()
        env.reset(seed=seed, options={"world": world})
        infos = _run(env, FrontierExplorer(), 600)
        assert infos[-1][2]["coverage"] >= 0.95, seed
        assert len(infos) < 400
        assert not any(info["intervened"] for _, _, info in infos)
        assert env.interventions == 0


def test_random_explorer_only_proposes_feasible_moves() -> None:
    world = _small_connected_world(3)
    env = _env(max_steps=300, target_coverage=1.0)
    env.reset(seed=0, options={"world": world})
    ex = make_explorer("random")
    assert isinstance(ex, RandomExplorer)
    ex.reset(np.random.default_rng(4))
    infos = _run(env, ex, 300)
    assert len(infos) == 300
    for a, feas, info in infos:
        assert feas[a] and not info["intervened"]
        assert a != NULL_ACTION or feas.sum() == 1
    # Same generator seed, same proposals.
    ex2 = RandomExplorer()
    ex2.reset(np.random.default_rng(4))
    env.reset(seed=0, options={"world": world})
    assert [a for a, _, _ in _run(env, ex2, 300)] == [a for a, _, _ in infos]


def test_frontier_explorer_finishes_despite_a_hidden_unknown() -> None:
    """Cell (0, 0) is free but sealed off by occupied (0, 1) and (1, 0); with a 1.2 m LiDAR
    the 45-degree beam from (1, 1) grazes the corner and ends before (0, 0)'s centre, so
    (0, 0) stays unknown forever and (1, 1) stays a frontier even after a visit."""
    grid = GridSpec(8, 8)
    world = world_from_obstacles(grid, boxes=np.array([[1.5, 0.5, 0.2, 0.2], [0.5, 1.5, 0.2, 0.2]]))
    assert world.occupied[0, 1] and world.occupied[1, 0] and world.n_free == 62
    env = _env(world=WorldConfig(rows=8, cols=8), lidar_range=1.2, target_coverage=0.98,
               max_steps=400)
    env.reset(seed=0, options={"world": world, "start": (1, 1)})
    infos = _run(env, FrontierExplorer(), 400)
    assert env.map.unknown[0, 0]
    assert env.view().context.frontier[1, 1]  # the frontier that can never be cleared
    # Everything reachable was found (61 of 62 free cells) and the agent did not stall.
    assert infos[-1][2]["coverage"] == 61 / 62
    first_full = next(t for t, (_, _, i) in enumerate(infos) if i["coverage"] == 61 / 62)
    assert first_full < 150
    assert not any(info["intervened"] for _, _, info in infos)
