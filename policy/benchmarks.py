"""Throughput of the explorer core: grid env steps per second, decision latency, frontier cap.

Figures for ``trailblaze bench``; every figure is a measurement, never a constant.
"""

from __future__ import annotations

import time

import numpy as np

from policy.actions import NULL_ACTION
from policy.env import GridEnvConfig, GridExploreEnv
from policy.explorers import FrontierExplorer


def grid_env_steps_per_s(
    episodes: int = 4, exploring_only: bool = False, observation: str = "paper", seed: int = 0
) -> float:
    """Env steps/s, one core, full graph observation, moves replayed from nearest frontier.

    The moves are recorded first (so the planner's own cost is not counted), then replayed
    on a fresh env of the same seed and timed. Default: whole 2,500-step nominal episodes,
    the evaluation protocol of the paper (and of ``trailblaze eval``), including the cheap
    standing-still tail once the map is explored. ``exploring_only`` stops each episode when
    the planner has nothing left to explore: almost every step then reaches a new cell and
    scans, the expensive case. Timed in CPU seconds of this process (one thread), so other
    load on the machine distorts the figure less than wall time would.
    """
    cfg = GridEnvConfig(terminate_on_coverage=False, observation=observation, max_steps=10**9)
    env = GridExploreEnv(cfg)
    ex = FrontierExplorer()
    recorded: list[list[int]] = []
    for e in range(episodes):
        env.reset(seed=seed + e)
        moves: list[int] = []
        for _ in range(2500):
            a = ex.act(env.view())
            if a == NULL_ACTION and exploring_only:
                break
            env.step(a)
            moves.append(a)
        recorded.append(moves)
    t0 = time.process_time()
    for e, moves in enumerate(recorded):
        env.reset(seed=seed + e)
        for a in moves:
            env.step(a)
    return sum(map(len, recorded)) / (time.process_time() - t0)


def frontier_cap_rate(episodes: int = 10, cap: int = 256, seed: int = 0) -> dict[str, float]:
    """How often the nominal world has more frontier cells than the padded graph holds."""
    env = GridExploreEnv(GridEnvConfig(terminate_on_coverage=False, max_frontiers=cap))
    ex = FrontierExplorer()
    counts = []
    for e in range(episodes):
        env.reset(seed=seed + e)
        for _ in range(1000):
            _, _, _, _, info = env.step(ex.act(env.view()))
            counts.append(info["frontiers"])
    c = np.asarray(counts)
    return {
        "frontier_cap": cap,
        "frontier_cap_hit_rate": float(np.mean(c > cap)),
        "frontiers_max": int(c.max()),
        "frontiers_p99": float(np.percentile(c, 99)),
    }


def random_moves_steps_per_s(steps: int = 5000, seed: int = 0) -> float:
    """Env steps/s under uniformly random moves (mostly revisits: the cheap case)."""
    env = GridExploreEnv(GridEnvConfig(terminate_on_coverage=False, max_steps=10**9))
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).integers(0, 9, steps)
    t0 = time.process_time()
    for a in actions:
        env.step(int(a))
    return steps / (time.process_time() - t0)


def latency_ms(name: str, decisions: int = 300, seed: int = 123) -> dict[str, float]:
    """Median and p95 wall time of one ``act`` (graph build + forward), one torch thread,
    along an episode of the explorer's own moves on a nominal world."""
    import torch

    from policy.explorers import make_explorer

    torch.set_num_threads(1)
    explorer = make_explorer(name)
    env = GridExploreEnv(GridEnvConfig(terminate_on_coverage=False))
    env.reset(seed=seed)
    explorer.reset(np.random.default_rng(0))
    times = []
    for _ in range(decisions):
        view = env.view()
        t0 = time.perf_counter()
        a = explorer.act(view)
        times.append(time.perf_counter() - t0)
        env.step(a)
    ms = 1000 * np.asarray(times)
    return {"median": float(np.median(ms)), "p95": float(np.percentile(ms, 95))}


def run_all(quick: bool = False) -> dict[str, float]:
    out: dict[str, float] = {}
    out["grid_env_steps_per_s"] = grid_env_steps_per_s(1 if quick else 4)
    out["grid_env_steps_per_s_exploring"] = grid_env_steps_per_s(1 if quick else 6, True)
    out["grid_env_steps_per_s_random_moves"] = random_moves_steps_per_s(2500 if quick else 10000)
    out.update(frontier_cap_rate(2 if quick else 10))
    n = 100 if quick else 300
    for name, key in (("sga", "decision_latency_ms"),
                      ("sga-paper", "decision_latency_ms_sga_paper"),
                      ("frontier", "decision_latency_ms_frontier")):
        lat = latency_ms(name, n)
        out[key] = lat["median"]
        out[key + "_p95"] = lat["p95"]
    return out
