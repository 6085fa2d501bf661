"""Grid-world evaluation: episodes in parallel workers, metrics (docs/DESIGN.md), Fig. sim plots.

Every explorer is evaluated on the same worlds: episode e draws its world and start from
seed ``seed + e``. As in the paper, episodes run the whole step budget (no stop at rho*).

Steps to a coverage level: the number of decisions after which coverage first reached it.
Episodes that never reach it count as infinitely long, so the median and quartiles are
those of all episodes; a quantile that falls among the "never" episodes is reported as null,
and ``never`` says how many there were.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from trailblaze.contracts import REPORT_STEPS as _REPORT_STEP_KEYS
from trailblaze.contracts import EvalMetrics
from trailblaze.policy.evaluation.stats import quartiles
from trailblaze.policy.explorers.base import Explorer
from trailblaze.policy.explorers.registry import make_explorer
from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
from trailblaze.policy.mapping.worlds import World, WorldConfig

THRESHOLDS = (0.8, 0.9, 0.95)
REPORT_STEPS = tuple(int(s) for s in _REPORT_STEP_KEYS)
"""The steps of ``coverage_at_step`` (the keys of the metrics contract, as ints)."""


WORLD_SOURCES: dict[str, Callable[[int], World]] = {}
"""Makers of episode worlds other than the forest, by ``EvalConfig.worlds`` name: each takes
an episode's seed. The physics side registers them (``trailblaze eval --worlds indoor`` or a
folder of maps, ``sim/world/worldsets.py``) before ``evaluate``; forked workers inherit them."""


@dataclass(frozen=True)
class EvalConfig:
    """One evaluation: an explorer over ``episodes`` random worlds."""

    explorer: str = "frontier"
    """``frontier``, ``random``, ``sga``, ``sga-paper`` or a checkpoint path."""
    episodes: int = 100
    """Number of worlds."""
    steps: int = 2500
    """Decisions per episode (the paper's n_s* = 2,500)."""
    size: tuple[int, int] = (WorldConfig.rows, WorldConfig.cols)
    """Grid rows, cols (the forest's; ``world``)."""
    obstacles: int = WorldConfig.circles
    """Circles per world (the forest's; ``world``)."""
    radius: tuple[float, float] = WorldConfig.radius
    """Circle radius range, metres (the forest's; ``world``)."""
    lidar_range: float = 5.0
    """LiDAR range l, metres."""
    seed: int = 1000
    """Episode e uses seed + e (disjoint from training seeds by default)."""
    workers: int = 0
    """Worker processes; 0 = one per CPU core."""
    greedy: bool = False
    """Learned policies take the most probable move instead of sampling."""
    max_frontiers: int = 256
    """Frontier cap of the graph observation (learned policies)."""
    worlds: str = "forest"
    """forest (the paper's random circles, ``size`` / ``obstacles`` / ``radius``) or the name
    of a registered ``WORLD_SOURCES`` maker (indoor floor plans, a folder of maps)."""

    @property
    def world(self) -> WorldConfig:
        """The forest's world config: ``WorldConfig`` (the one home of the world's fields and
        defaults) with the three this evaluation sets, ``size``, ``obstacles``, ``radius``."""
        rows, cols = self.size
        return WorldConfig(rows=rows, cols=cols, circles=self.obstacles, radius=self.radius)

    def env_config(self, observation: str = "paper") -> GridEnvConfig:
        return GridEnvConfig(
            world=self.world,
            lidar_range=self.lidar_range,
            max_steps=self.steps,
            terminate_on_coverage=False,
            observation=observation,
            max_frontiers=self.max_frontiers,
        )


@dataclass
class EpisodeResult:
    seed: int
    coverage: np.ndarray = field(repr=False)
    """(steps,) coverage after each decision."""
    interventions: int = 0
    decisions: int = 0
    wall_s: float = 0.0


def _observation_of(explorer: Explorer) -> str:
    return getattr(explorer, "observation", "paper")


def run_episodes(cfg: EvalConfig, seeds: list[int], explorer: Explorer | None = None) -> list:
    """Run the episodes of ``seeds`` in lock-step (so a learned policy can batch its forward)."""
    explorer = explorer or make_explorer(cfg.explorer, greedy=cfg.greedy)
    env_cfg = cfg.env_config(_observation_of(explorer))
    envs = [GridExploreEnv(env_cfg) for _ in seeds]
    # A learned explorer decides for all episodes of the chunk in one batched forward pass
    # (sampling from one generator seeded by the chunk); a classical one gets one copy each.
    batch = hasattr(explorer, "act_batch")
    explorers = [explorer] if batch else [make_explorer(cfg.explorer) for _ in seeds]
    t0 = time.perf_counter()
    for env, s in zip(envs, seeds, strict=True):
        env.reset(seed=s, options=None if cfg.worlds == "forest" else
                  {"world": WORLD_SOURCES[cfg.worlds](s)})
    for ex, s in zip(explorers, seeds, strict=False):
        ex.reset(np.random.default_rng([s, 7]))
    for ex, env in zip(explorers, envs, strict=False):
        if hasattr(ex, "bind_world"):  # the oracle: the true map, eval only
            ex.bind_world(env.world.occupied, env.world.grid, env_cfg.lidar_range,
                          env_cfg.lidar_beams)
    cov = np.zeros((len(seeds), cfg.steps))
    for t in range(cfg.steps):
        views = [env.view() for env in envs]
        if batch:
            actions = explorer.act_batch(views)
        else:
            actions = [ex.act(v) for ex, v in zip(explorers, views, strict=True)]
        for e, (env, a) in enumerate(zip(envs, actions, strict=True)):
            _, _, _, _, info = env.step(int(a))
            cov[e, t] = info["coverage"]
    wall = (time.perf_counter() - t0) / len(seeds)
    return [
        EpisodeResult(s, cov[e], envs[e].interventions, envs[e].steps, wall)
        for e, s in enumerate(seeds)
    ]


def _worker(args: tuple[EvalConfig, list[int]]) -> list[EpisodeResult]:
    import torch

    torch.set_num_threads(1)
    cfg, seeds = args
    return run_episodes(cfg, seeds)


def evaluate(cfg: EvalConfig, progress: bool = True) -> list[EpisodeResult]:
    """All episodes of ``cfg``, spread over worker processes, in seed order."""
    seeds = [cfg.seed + e for e in range(cfg.episodes)]
    workers = cfg.workers or os.cpu_count() or 1
    chunk = 4 if cfg.explorer not in ("frontier", "random") else 1
    jobs = [(cfg, seeds[i : i + chunk]) for i in range(0, len(seeds), chunk)]
    from tqdm import tqdm

    bar = tqdm(total=len(seeds), desc=f"eval {cfg.explorer}", unit="ep", disable=not progress)
    results: list[EpisodeResult] = []
    if workers == 1 or len(jobs) == 1:
        for job in jobs:
            results += _worker(job)
            bar.update(len(job[1]))
    else:
        with mp.get_context("fork").Pool(min(workers, len(jobs))) as pool:
            for res in pool.imap_unordered(_worker, jobs):
                results += res
                bar.update(len(res))
                cov = np.median([r.coverage[min(999, cfg.steps - 1)] for r in results])
                bar.set_postfix(cov1000=f"{cov:.3f}")
    bar.close()
    return sorted(results, key=lambda r: r.seed)


def steps_to(coverage: np.ndarray, level: float) -> np.ndarray:
    """(episodes,) decisions until coverage >= level (inf if never); coverage is (E, T)."""
    hit = coverage >= level
    first = np.argmax(hit, axis=1).astype(float) + 1
    first[~hit.any(axis=1)] = np.inf
    return first


def _quantiles(v: np.ndarray) -> dict:
    """Quartiles of steps-to-coverage (never-reaching episodes are inf) and how many never."""
    return {**quartiles(v), "never": int(np.sum(~np.isfinite(v)))}


def metrics(cfg: EvalConfig, results: list[EpisodeResult]) -> EvalMetrics:
    """The docs/DESIGN.md metrics.json object."""
    cov = np.stack([r.coverage for r in results])
    rate = np.array([r.interventions / max(r.decisions, 1) for r in results])
    return {
        "explorer": cfg.explorer,
        "episodes": len(results),
        "seed": cfg.seed,
        "size": list(cfg.size),
        "obstacles": cfg.obstacles,
        "steps": cfg.steps,
        "steps_to_coverage": {str(t): _quantiles(steps_to(cov, t)) for t in THRESHOLDS},
        "coverage_at_step": {  # null past the step budget
            str(s): quartiles(cov[:, s - 1])["median"] if s <= cfg.steps else None
            for s in REPORT_STEPS
        },
        "intervention_rate": quartiles(rate),
        "final_coverage_median": quartiles(cov[:, -1])["median"],
        "wall_s_per_episode": float(np.mean([r.wall_s for r in results])),
        "config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(cfg).items()
                   if k != "worlds" or v != "forest"},  # forest: the config as before
    }


def save(out: Path, cfg: EvalConfig, results: list[EpisodeResult]) -> dict:
    """Write metrics.json and episodes.npz (coverage curves) to ``out``; returns the metrics."""
    out.mkdir(parents=True, exist_ok=True)
    m = metrics(cfg, results)
    (out / "metrics.json").write_text(json.dumps(m, indent=2) + "\n")
    np.savez_compressed(
        out / "episodes.npz",
        seeds=np.array([r.seed for r in results]),
        coverage=np.stack([r.coverage for r in results]).astype(np.float32),
        interventions=np.array([r.interventions for r in results]),
        decisions=np.array([r.decisions for r in results]),
        explorer=np.array(cfg.explorer),
    )
    return m
