"""Would `utility` be much faster if it knew the true information gain? (issue 15)

    python -m scripts.oracle_gain [--worlds N] [--lams 0.15,0.3,0.5]

A privileged variant of the utility frontier explorer counts as a frontier's gain only the
unknown cells within range that are free in the ground truth (obstacle interiors are never
seen, so they are no gain), a thing no deployable planner knows. Runs it and the shipped
`utility` on TRAINING worlds (seeds 0..N-1 of the nominal grid world, 1,000 steps, as
scripts/tune_baselines.py) and prints the median steps to 95 % and the median paired ratio.
If perfect gains barely help, the one-step frontier choice is near its ceiling and a policy
that only imitates it cannot beat it by 10 %.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import trailblaze.policy.explorers.utility as U
from scripts import tune_baselines as tune
from trailblaze.policy.gridworld.env import GridExploreEnv


def steps_to_95(seeds: list[int], lam: float | None, oracle: bool, steps: int) -> np.ndarray:
    """Decisions to 95 % coverage per world (inf: never within ``steps``)."""
    shipped = U.unknown_within

    def privileged(env: GridExploreEnv) -> None:  # the gain counts only truly free cells
        free = ~env.world.occupied
        U.unknown_within = lambda unknown, radius: shipped(unknown & free, radius)

    try:
        return tune.steps_to_95("utility", {} if lam is None else {"lam": lam}, seeds, steps,
                                on_reset=privileged if oracle else None)
    finally:
        U.unknown_within = shipped


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=50, help="training worlds 0..N-1 (default 50)")
    ap.add_argument("--lams", default="0.15,0.3,0.5", help="lambdas of the privileged variant")
    ap.add_argument("--steps", type=int, default=1000)
    a = ap.parse_args()
    seeds = list(range(a.worlds))
    base = steps_to_95(seeds, None, False, a.steps)
    med = float(np.percentile(base, 50, method="lower"))
    print(f"utility (shipped, lambda {U.DEFAULT_LAMBDA}): median {med:.0f}", flush=True)
    rows = {"utility": med}
    for lam in (float(v) for v in a.lams.split(",")):
        o = steps_to_95(seeds, lam, True, a.steps)
        m = float(np.percentile(o, 50, method="lower"))
        ratio = float(np.median(o / base))
        rows[f"oracle-gain lambda {lam}"] = m
        print(f"oracle gain, lambda {lam}: median {m:.0f}, median paired ratio {ratio:.3f}",
              flush=True)
    print(json.dumps({"worlds": a.worlds, "median_steps_to_95": rows}))


if __name__ == "__main__":
    main()
