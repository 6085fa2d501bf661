"""Quick grid-world evaluation of explorers on the same nominal worlds (training sanity check)."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from trailblaze.policy.evaluation import benchmarks as policy_benchmarks
from trailblaze.policy.explorers.base import Explorer
from trailblaze.policy.explorers.registry import make_explorer
from trailblaze.policy.gridworld.env import GridExploreEnv


def evaluate(name: str, seeds: list[int], steps: int, greedy: bool = False) -> dict:
    """Median steps to 95 % coverage and median coverage at step 1000 over ``seeds`` worlds."""
    kw = {"greedy": greedy} if name not in ("frontier", "random") else {}
    res = evaluate_explorer(make_explorer(name, **kw), seeds, steps)
    res["explorer"] = name + (" (greedy)" if greedy else "")
    return res


def evaluate_explorer(explorer: Explorer, seeds: list[int], steps: int) -> dict:
    """Run ``explorer`` on the worlds of ``seeds`` in lockstep; summary figures."""
    envs = [GridExploreEnv(terminate_on_coverage=False, max_steps=steps) for _ in seeds]
    for env, s in zip(envs, seeds, strict=True):
        env.reset(seed=s)
    explorer.reset(np.random.default_rng(seeds[0]))
    t95 = np.full(len(seeds), np.inf)
    cov1000 = np.zeros(len(seeds))
    interventions = np.zeros(len(seeds))
    t0 = time.perf_counter()
    for t in range(1, steps + 1):
        views = [e.view() for e in envs]
        if hasattr(explorer, "act_batch"):
            acts = explorer.act_batch(views)
        else:
            acts = [explorer.act(v) for v in views]
        for i, (env, a) in enumerate(zip(envs, acts, strict=True)):
            _, _, _, _, info = env.step(a)
            if info["coverage"] >= 0.95 and not np.isfinite(t95[i]):
                t95[i] = t
            if t == 1000:
                cov1000[i] = info["coverage"]
            interventions[i] = info["interventions"]
        if t >= 1000 and np.isfinite(t95).all():
            break
    if t < 1000:
        cov1000[:] = [e.coverage for e in envs]
    return {
        "explorer": explorer.name,
        "worlds": len(seeds),
        "median_steps_to_95": float(np.median(t95)),
        "q1_q3_steps_to_95": [float(np.percentile(t95, 25)), float(np.percentile(t95, 75))],
        "never_95": int(np.sum(~np.isfinite(t95))),
        "median_coverage_at_1000": float(np.median(cov1000)),
        "intervention_rate_median": float(np.median(interventions / t)),
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def latency_ms(name: str, decisions: int = 300) -> dict:
    """Median and p95 wall time of one ``act`` (graph build + forward), one torch thread."""
    lat = policy_benchmarks.latency_ms(name, decisions)
    return {"explorer": name, "latency_ms_median": round(lat["median"], 3),
            "latency_ms_p95": round(lat["p95"], 3)}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("explorers", nargs="+")
    p.add_argument("--worlds", type=int, default=30)
    p.add_argument("--seed", type=int, default=500_000)
    p.add_argument("--steps", type=int, default=1500)
    p.add_argument("--greedy", action="store_true")
    p.add_argument("--latency", action="store_true", help="time one decision instead")
    a = p.parse_args()
    import torch

    torch.set_num_threads(1)  # 2 threads on 2 busy cores were 6x slower for these tiny graphs
    if a.latency:
        for name in a.explorers:
            print(json.dumps(latency_ms(name)), flush=True)
        return
    seeds = list(range(a.seed, a.seed + a.worlds))
    for name in a.explorers:
        print(json.dumps(evaluate(name, seeds, a.steps, a.greedy)), flush=True)


if __name__ == "__main__":
    main()
