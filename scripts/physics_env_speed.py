"""Wall time per step and per reset of ``Trailblaze/ExplorePhysics-v0``, planar and legged.

    python -m scripts.physics_env_speed [SCENARIO] [EPISODES] [DECISIONS]

Random moves (one numpy Generator, seed 0) from episode seeds 0..EPISODES-1; the median over
episodes of the mean ms per decision, and of the reset (world build, stand, first scan).
"""

from __future__ import annotations

import json
import statistics
import sys
import time

import numpy as np

from trailblaze.sim.envs.gym_env import ExplorePhysicsEnv


def speed(scenario: str, episodes: int, decisions: int) -> dict[str, dict[str, float]]:
    out = {}
    rng = np.random.default_rng(0)
    for loc in ("planar", "legged"):
        env = ExplorePhysicsEnv(scenario, locomotion=loc, max_decisions=decisions)
        env.reset(seed=0)  # warm-up: first-call costs out of the figures
        step_ms, reset_ms, n = [], [], 0
        for seed in range(episodes):
            t = time.perf_counter()
            env.reset(seed=seed)
            reset_ms.append((time.perf_counter() - t) * 1e3)
            t, k, done = time.perf_counter(), 0, False
            while not done:
                *_, term, trunc, _ = env.step(int(rng.integers(9)))
                k, done = k + 1, term or trunc
            step_ms.append((time.perf_counter() - t) * 1e3 / k)
            n += k
        out[loc] = {"ms_per_decision_median": round(statistics.median(step_ms), 1),
                    "ms_per_reset_median": round(statistics.median(reset_ms), 1),
                    "decisions": n, "episodes": episodes}
    return out


if __name__ == "__main__":
    args = sys.argv[1:]
    print(json.dumps(speed(args[0] if args else "quick", int(args[1]) if len(args) > 1 else 5,
                           int(args[2]) if len(args) > 2 else 20), indent=2))
