"""The tour planner (policy.explorers.tour), the omniscient reference and its lower bound
(policy.explorers.oracle), and their open-path TSP (policy.explorers.tsp)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from trailblaze.policy.explorers.oracle import (
    OracleExplorer,
    OracleNotBound,
    lower_bound,
    visibility,
)
from trailblaze.policy.explorers.registry import BASELINES, EVAL_ONLY, make_explorer
from trailblaze.policy.explorers.tour import TourExplorer, frontier_clusters
from trailblaze.policy.explorers.tsp import open_path, path_cost
from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
from trailblaze.policy.mapping.grid import FREE
from trailblaze.policy.mapping.worlds import WorldConfig, generate_world


def _small_connected_world(seed: int):
    cfg = WorldConfig(rows=16, cols=16, circles=6, radius=(0.5, 1.5))
    rng = np.random.default_rng(seed)
    while True:  # every free cell reachable, so full coverage is possible
        w = generate_world(rng, cfg)
        if np.count_nonzero(w.largest_region()) == w.n_free:
            return w


def _env(steps: int = 400) -> GridExploreEnv:
    return GridExploreEnv(GridEnvConfig(world=WorldConfig(rows=16, cols=16), lidar_range=3.0,
                                        max_frontiers=64, max_steps=steps,
                                        terminate_on_coverage=False))


def _run(ex, seed: int, steps: int = 400) -> list[float]:
    env = _env(steps)
    env.reset(seed=seed, options={"world": _small_connected_world(seed)})
    ex.reset(np.random.default_rng(seed))
    if hasattr(ex, "bind_world"):
        ex.bind_world(env.world.occupied, env.world.grid, env.cfg.lidar_range,
                      env.cfg.lidar_beams)
    cov = []
    for _ in range(steps):
        view = env.view()
        a = ex.act(view)
        feas = view.context.feasible.copy()
        feas[4] = False
        if feas.any():  # a feasible non-null move exists: the proposal is one of them
            assert view.context.feasible[a]
        _, _, _, _, info = env.step(a)
        cov.append(info["coverage"])
    return cov


def _first(cov: list[float], level: float) -> float:
    return next((t + 1 for t, c in enumerate(cov) if c >= level), np.inf)


def test_open_path_is_near_optimal_on_small_instances() -> None:
    """A local optimum of OR-Tools' greedy descent: the best path on most instances, within
    10 % of it on all (measured: 8 of these 10 optimal, the other two 3 moves longer)."""
    rng = np.random.default_rng(0)
    optimal = 0
    for _ in range(10):
        pts = rng.uniform(0, 30, (7, 2))
        d = np.rint(np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))).astype(int)
        order = open_path(d)
        assert sorted(order) == list(range(1, 7))
        assert open_path(d) == order  # no time limit: the same matrix, the same order
        best = min(path_cost(d, list(p)) for p in itertools.permutations(range(1, 7)))
        assert path_cost(d, order) <= 1.1 * best
        optimal += path_cost(d, order) == best
    assert optimal >= 7


def test_open_path_drops_a_far_node_whose_prize_does_not_pay() -> None:
    d = np.array([[0, 1, 2, 50], [1, 0, 1, 49], [2, 1, 0, 48], [50, 49, 48, 0]])
    assert open_path(d) == [1, 2, 3]
    assert open_path(d, np.array([0, 100, 100, 5])) == [1, 2]
    assert open_path(d, np.array([0, 100, 100, 500])) == [1, 2, 3]


def test_clusters_partition_the_goal_cells_within_the_extent() -> None:
    rng = np.random.default_rng(1)
    goal = rng.random((30, 30)) < 0.3
    parts = frontier_clusters(goal, 5)
    cells = np.concatenate(parts)
    assert len(cells) == np.count_nonzero(goal)
    assert len({tuple(c) for c in cells}) == len(cells)
    assert goal[cells[:, 0], cells[:, 1]].all()
    for p in parts:
        assert (p.max(axis=0) - p.min(axis=0)).max() < 5
    assert frontier_clusters(np.zeros((4, 4), bool), 5) == []


def test_names() -> None:
    assert "tour" in BASELINES and "oracle" in EVAL_ONLY and "oracle" not in BASELINES
    assert isinstance(make_explorer("tour", cluster_extent=4), TourExplorer)
    assert isinstance(make_explorer("oracle"), OracleExplorer)
    with pytest.raises(ValueError):
        TourExplorer(cluster_extent=0)


@pytest.mark.parametrize("seed", [1, 2])
def test_tour_explores_a_small_world_fully(seed: int) -> None:
    ex = TourExplorer()
    cov = _run(ex, seed)
    assert cov[-1] == 1.0
    assert _first(cov, 1.0) < 300
    assert ex.plans > 0


def test_tour_targets_an_unvisited_frontier_first_in_its_tour() -> None:
    env = _env()
    env.reset(seed=3, options={"world": _small_connected_world(3)})
    ex = TourExplorer(standoff=0)
    ex.reset(np.random.default_rng(0))
    for _ in range(5):
        view = env.view()
        target = ex.plan(view)
        assert target == ex.tour[0]
        assert view.frontier[target] and view.visits[target] == 0
        assert len(ex.tour) == len(ex.gains) >= 1
        env.step(ex.act(view))


@pytest.mark.parametrize("gain", ["disc", "rays"])
def test_tour_with_either_gain_explores_a_small_world_fully(gain: str) -> None:
    ex = TourExplorer(gain=gain, standoff=0)
    cov = _run(ex, 4)
    assert cov[-1] == 1.0 and _first(cov, 1.0) < 300


def test_a_standoff_viewpoint_is_a_free_unvisited_cell_near_the_frontier_that_sees() -> None:
    from scipy import ndimage

    from trailblaze.policy.mapping.gain import visible_unknown

    env = _env()
    env.reset(seed=5, options={"world": _small_connected_world(5)})
    ex = TourExplorer(gain="rays", standoff=2)
    ex.reset(np.random.default_rng(0))
    off_frontier = 0
    for _ in range(40):
        view = env.view()
        target = ex.plan(view)
        if target is None:
            break
        near = ndimage.binary_dilation(view.frontier & (view.visits == 0), np.ones((3, 3), bool),
                                       iterations=2)
        assert view.map.state[target] == FREE and view.visits[target] == 0 and near[target]
        assert visible_unknown(view.map.state, np.array([target]), 5.0)[0] > 0
        off_frontier += not view.frontier[target]
        env.step(ex.act(view))
    assert off_frontier > 0  # it does stop short of the frontier


def test_tour_rejects_an_unknown_gain_and_a_negative_standoff() -> None:
    with pytest.raises(ValueError, match="gain must be one of disc, rays"):
        TourExplorer(gain="cone")
    with pytest.raises(ValueError, match="standoff"):
        TourExplorer(standoff=-1)


def test_oracle_refuses_without_the_true_map() -> None:
    env = _env()
    env.reset(seed=1, options={"world": _small_connected_world(1)})
    ex = make_explorer("oracle")
    ex.reset(np.random.default_rng(0))
    with pytest.raises(OracleNotBound, match="eval. only"):
        ex.act(env.view())


def test_visibility_is_the_grid_worlds_own_scan() -> None:
    env = _env()
    env.reset(seed=4, options={"world": _small_connected_world(4)})
    w = env.world
    vis = visibility(w.occupied, w.grid, env.cfg.lidar_range, env.cfg.lidar_beams)
    i, j = env.cell
    row = np.zeros(w.occupied.size, bool)
    row[vis[i * w.grid.cols + j].indices] = True
    assert np.array_equal(row, (env.map.state == FREE).ravel() & ~w.occupied.ravel())
    assert vis[np.flatnonzero(w.occupied.ravel())].nnz == 0


@pytest.mark.parametrize("seed", [1, 2, 5])
def test_oracle_beats_nearest_frontier_and_respects_the_bound(seed: int) -> None:
    oracle = OracleExplorer()
    cov_o = _run(oracle, seed, 300)
    cov_f = _run(make_explorer("frontier"), seed, 300)
    assert _first(cov_o, 0.95) <= _first(cov_f, 0.95)
    env = _env()
    env.reset(seed=seed, options={"world": _small_connected_world(seed)})
    w = env.world
    vis = visibility(w.occupied, w.grid, env.cfg.lidar_range, env.cfg.lidar_beams)
    bound = lower_bound(vis, ~w.occupied, env.cell, 0.95)
    assert 0 < bound <= _first(cov_o, 0.95)
    assert cov_o[-1] == 1.0  # past the goal it plans for everything that can be seen


def test_bench_times_the_decisions_of_tour_and_oracle() -> None:
    from trailblaze.policy.evaluation.benchmarks import latency_ms

    for name in ("tour", "oracle"):
        lat = latency_ms(name, decisions=15)
        assert 0 < lat["median"] <= lat["p95"]


def test_eval_runs_the_oracle_on_the_true_map_and_run_refuses_it(tmp_path) -> None:
    import json

    from trailblaze.sim.cli import main

    rc = main(["eval", "--explorer", "oracle,tour", "--episodes", "2", "--steps", "200",
               "--size", "14", "14", "--obstacles", "3", "--lidar-range", "3", "--seed", "7",
               "--workers", "1", "--quiet", "--out", str(tmp_path)])
    assert rc == 0
    o = json.loads((tmp_path / "oracle" / "metrics.json").read_text())
    t = json.loads((tmp_path / "tour" / "metrics.json").read_text())
    assert o["explorer"] == "oracle" and o["steps_to_coverage"]["0.95"]["never"] == 0
    assert o["steps_to_coverage"]["0.95"]["median"] <= t["steps_to_coverage"]["0.95"]["median"]
    # A physics run cannot know the true map: bad input, nothing run.
    assert main(["run", "quick", "--explorer", "oracle", "--quiet"]) == 2
