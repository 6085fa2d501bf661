"""Grid search of the classical baselines' parameters on TRAINING worlds (never the held-out).

    python -m scripts.tune_baselines --worlds 20 --out runs/tune-baselines

Worlds: the nominal setting (50 x 50, 45 circles, LiDAR 5 m) with seeds 0 .. worlds-1, the
training seeds (``trailblaze eval`` defaults to 1000+, the held-out worlds are 777000+;
both are refused here). Each episode stops at 95 % coverage or after ``--steps``; the score is
the median steps to 95 % (an episode that never gets there counts as infinite), ties broken
by the mean over the episodes that got there. Writes OUT/table.md and OUT/tune.json, and
prints the best setting per explorer (ship it as the module default).
"""

from __future__ import annotations

import argparse
import itertools
import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from trailblaze.policy.explorers.registry import make_explorer
from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv

GRID: dict[str, dict[str, list]] = {
    "utility": {"lam": [0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5]},
    "mmpf": {"k_attract": [1.0, 3.0, 10.0], "link": [2, 3, 5]},
    # docs/EXPLORATION.md, "Tuning": screened one setting at a time with --values
    "tour": {"cluster_extent": [6, 9, 12, 16], "prize": [0.15, 0.3, 0.6, 1.0]},
}
HELD_OUT = range(777000, 777100)


def steps_to_95(name: str, params: dict, seeds: list[int], steps: int,
                on_reset: Callable[[GridExploreEnv], None] | None = None) -> np.ndarray:
    """(worlds,) decisions to 95 % coverage per world (inf where never within ``steps``);
    ``on_reset`` sees each world's environment after its reset, before the first move."""
    out = np.full(len(seeds), np.inf)
    for e, s in enumerate(seeds):
        env = GridExploreEnv(GridEnvConfig(terminate_on_coverage=False, max_steps=steps))
        env.reset(seed=s)
        if on_reset is not None:
            on_reset(env)
        ex = make_explorer(name, **params)
        ex.reset(np.random.default_rng([s, 7]))
        for t in range(steps):
            _, _, _, _, info = env.step(ex.act(env.view()))
            if info["coverage"] >= 0.95:
                out[e] = t + 1
                break
    return out


def score(v: np.ndarray) -> tuple[float, float]:
    fin = v[np.isfinite(v)]
    return float(np.percentile(v, 50, method="lower")), float(fin.mean()) if len(fin) else np.inf


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--worlds", type=int, default=50, help="training worlds, seeds 0..N-1")
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--explorers", default="utility,mmpf")
    p.add_argument("--values", action="append", default=[], metavar="PARAM=V1,V2",
                   help="search only these values of one parameter (e.g. lam=0.05,0.15)")
    p.add_argument("--out", type=Path, default=Path("runs/tune-baselines"))
    a = p.parse_args(argv)
    for spec in a.values:
        key, _, vals = spec.partition("=")
        for grid in GRID.values():
            if key in grid:
                grid[key] = [type(grid[key][0])(v) for v in vals.split(",")]
    seeds = list(range(a.first_seed, a.first_seed + a.worlds))
    if any(s >= 1000 for s in seeds) or set(seeds) & set(HELD_OUT):
        p.error("tuning uses training seeds only (< 1000)")
    rows, best = [], {}
    base = steps_to_95("frontier", {}, seeds, a.steps)
    rows.append({"explorer": "frontier", "params": {}, "median": score(base)[0],
                 "mean": score(base)[1], "never": int(np.sum(~np.isfinite(base)))})
    print(f"frontier: median {rows[0]['median']:.0f}", flush=True)
    for name in a.explorers.split(","):
        keys = list(GRID[name])
        for values in itertools.product(*(GRID[name][k] for k in keys)):
            params = dict(zip(keys, values, strict=True))
            t0 = time.perf_counter()
            v = steps_to_95(name, params, seeds, a.steps)
            med, mean = score(v)
            row = {"explorer": name, "params": params, "median": med, "mean": mean,
                   "never": int(np.sum(~np.isfinite(v))), "wall_s": time.perf_counter() - t0}
            rows.append(row)
            print(f"{name} {params}: median {med:.0f} mean {mean:.1f} never {row['never']} "
                  f"({row['wall_s']:.0f} s)", flush=True)
            if name not in best or (med, mean) < (best[name]["median"], best[name]["mean"]):
                best[name] = row
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "tune.json").write_text(json.dumps({"seeds": [seeds[0], seeds[-1]], "steps": a.steps,
                                                 "rows": rows, "best": best}, indent=2) + "\n")
    lines = [f"Training worlds {seeds[0]}-{seeds[-1]} (nominal), steps to 95 % coverage.", "",
             "| explorer | parameters | median | mean (reached) | never |", "|---|---|---|---|---|"]
    for r in rows:
        ps = ", ".join(f"{k}={v}" for k, v in r["params"].items()) or "-"
        mark = " **best**" if best.get(r["explorer"]) is r else ""
        lines.append(f"| {r['explorer']} | {ps}{mark} | {r['median']:.0f} | {r['mean']:.1f} | "
                     f"{r['never']} |")
    (a.out / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
