"""Throughput of the explorer core: grid env steps per second, decision latency, frontier cap.

Figures for ``trailblaze bench``; every figure is a measurement, never a constant.
"""

from __future__ import annotations

import time

import numpy as np

from trailblaze.policy.explorers.classical import FrontierExplorer
from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
from trailblaze.policy.mapping.actions import NULL_ACTION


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

    from trailblaze.policy.explorers.registry import make_explorer

    torch.set_num_threads(1)
    explorer = make_explorer(name)
    env = GridExploreEnv(GridEnvConfig(terminate_on_coverage=False))
    env.reset(seed=seed)
    explorer.reset(np.random.default_rng(0))
    if hasattr(explorer, "bind_world"):  # the oracle: its per-world set-up is not a decision
        explorer.bind_world(env.world.occupied, env.world.grid, env.cfg.lidar_range,
                            env.cfg.lidar_beams)
    times = []
    for _ in range(decisions):
        view = env.view()
        t0 = time.perf_counter()
        a = explorer.act(view)
        times.append(time.perf_counter() - t0)
        env.step(a)
    ms = 1000 * np.asarray(times)
    return {"median": float(np.median(ms)), "p95": float(np.percentile(ms, 95))}


def training_steps_per_s(observation: str = "paper", n_envs: int = 16, n_steps: int = 1024,
                         mini_batches: int = 64, epochs: int = 8, threads: int = 2,
                         rollouts: int = 1) -> dict[str, float]:
    """PPO training throughput: ``rollouts`` rollouts of ``n_steps * n_envs`` env steps and
    their updates, through ``policy.learn.training.train`` (the real loop, outputs in a temp
    dir)."""
    import json
    import tempfile
    from pathlib import Path

    import torch

    from trailblaze.policy.learn.config import TrainConfig
    from trailblaze.policy.learn.training import train  # deferred: torch + SB3 take seconds

    with tempfile.TemporaryDirectory() as tmp:
        cfg = TrainConfig(reward="sga", observation=observation,
                          timesteps=rollouts * n_steps * n_envs, n_envs=n_envs,
                          n_steps=n_steps, mini_batches=mini_batches,
                          n_epochs=epochs, threads=threads, progress=False, out=Path(tmp))
        before = torch.get_num_threads()
        try:
            path = train(cfg)
        finally:
            torch.set_num_threads(before)
        meta = json.loads(Path(path).with_suffix(".json").read_text())
    steps = meta["timesteps"]
    return {
        "steps_per_s": meta["ppo_steps_per_s"],
        "rollout_steps_per_s": round(steps / max(meta["rollout_s"], 1e-9), 1),
        "update_ms_per_sample_epoch": round(
            1000 * meta["update_s"] / max(steps * epochs, 1), 3),
    }


def training_benchmarks(quick: bool = False) -> dict[str, float]:
    """``trailblaze bench --only train``: both shipped training setups, 2 torch threads for the
    updates (rollouts run on one): ``sga-paper``'s (paper observation, 8 epochs, 64
    mini-batches) and ``sga``'s (our observation, 4 epochs, 8 mini-batches)."""
    div = 8 if quick else 1
    out: dict[str, float] = {}
    for key, kw in (
        ("train_paper", dict(observation="paper", epochs=8, mini_batches=64, n_envs=16,
                             n_steps=1024 // div)),
        ("train_sga", dict(observation="trailblaze", epochs=4, mini_batches=8, n_envs=4,
                           n_steps=512 // div)),
    ):
        res = training_steps_per_s(**kw)
        out.update({f"{key}_{k}": v for k, v in res.items()})
    return out


def run_all(quick: bool = False) -> dict[str, float]:
    out: dict[str, float] = {}
    out["grid_env_steps_per_s"] = grid_env_steps_per_s(1 if quick else 4)
    out["grid_env_steps_per_s_exploring"] = grid_env_steps_per_s(1 if quick else 6, True)
    out["grid_env_steps_per_s_random_moves"] = random_moves_steps_per_s(2500 if quick else 10000)
    out.update(frontier_cap_rate(2 if quick else 10))
    n = 100 if quick else 300
    for name, key in (("sga", "decision_latency_ms"),
                      ("sga-paper", "decision_latency_ms_sga_paper"),
                      ("frontier", "decision_latency_ms_frontier"),
                      ("utility", "decision_latency_ms_utility"),
                      ("mmpf", "decision_latency_ms_mmpf"),
                      ("tour", "decision_latency_ms_tour"),
                      ("gnn-tour", "decision_latency_ms_gnn_tour"),
                      ("oracle", "decision_latency_ms_oracle")):
        lat = latency_ms(name, n)
        out[key] = lat["median"]
        out[key + "_p95"] = lat["p95"]
    return out
