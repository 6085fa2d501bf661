"""Steps to coverage of explorers against the omniscient reference and the analytic bound.

    python -m scripts.exploration_table --explorers utility,tour,oracle \
        --worlds 777000:777100 --out runs/exploration/nominal
    python -m scripts.exploration_table --explorers utility,tour,oracle --worlds 777000:777030 \
        --obstacles 65 --out runs/exploration/forest_dense
    python -m scripts.exploration_table --explorers utility,tour,oracle --worlds 777000:777030 \
        --size 75 75 --obstacles 101 --out runs/exploration/forest_large
    python -m scripts.exploration_table --explorers utility,tour,oracle --worlds 777000:777030 \
        --kind indoor --out runs/exploration/indoor

The grid world of ``trailblaze eval`` (world e from seed e: the same worlds as ``trailblaze
eval --seed FIRST``; ``--kind indoor``: the generated floor plan of each seed, as
``trailblaze eval --worlds indoor``), each episode run until it reaches the highest coverage
level (95 %) or the step budget, so a world costs only the steps that the metric reads (an
eval runs the whole budget). Per world and explorer: decisions to 80, 90 and 95 % (inf:
never; a learned explorer samples its moves from the seed's own stream, ``NAME@greedy``
takes the likeliest), and the analytic lower bound on the decisions to 95 %
(``policy/explorers/oracle.py`` ``lower_bound``). Writes OUT/table.json (every world's
figures) and OUT/table.md: median and quartiles of the steps to 95 %
(``policy/evaluation/stats.py`` ``quartiles``), how many never reached it, and each
explorer's ratio to the oracle (of the medians, and the median of the per-world ratios).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np

from trailblaze.policy.evaluation.stats import quartiles
from trailblaze.policy.explorers.oracle import lower_bound, visibility
from trailblaze.policy.explorers.registry import make_explorer
from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
from trailblaze.policy.mapping.worlds import WorldConfig

LEVELS = (0.8, 0.9, 0.95)


def _env(a: argparse.Namespace) -> GridExploreEnv:
    return GridExploreEnv(GridEnvConfig(
        world=WorldConfig(rows=a.size[0], cols=a.size[1], circles=a.obstacles),
        terminate_on_coverage=False, max_steps=a.steps))


def _reset(a: argparse.Namespace, env: GridExploreEnv, seed: int) -> None:
    if a.kind == "indoor":
        from trailblaze.sim.world.worldsets import indoor_worlds

        env.reset(seed=seed, options={"world": indoor_worlds(*a.size)(seed)})
    else:
        env.reset(seed=seed)


def world_row(job: tuple[argparse.Namespace, int, dict | None]) -> dict:
    """The steps to each level on world ``seed`` of every explorer the stored ``row`` (if
    any) lacks, the bound and wall times, merged into it."""
    import torch

    torch.set_num_threads(1)
    a, seed, row = job
    row = row or {"seed": seed, "steps": {}, "wall_s": {}}
    for name in a.explorers:
        if name in row["steps"]:
            continue
        env = _env(a)
        _reset(a, env, seed)
        base, _, mode = name.partition("@")  # NAME@greedy: a learned policy's likeliest move
        ex = make_explorer(base, greedy=True) if mode == "greedy" else make_explorer(base)
        ex.reset(np.random.default_rng([seed, 7]))
        t0 = time.perf_counter()
        if hasattr(ex, "bind_world"):
            ex.bind_world(env.world.occupied, env.world.grid, env.cfg.lidar_range,
                          env.cfg.lidar_beams)
            if "bound" not in row:
                row["bound"] = lower_bound(ex._vis, ex._free, env.cell, LEVELS[-1])
        got = [None] * len(LEVELS)
        for t in range(a.steps):
            _, _, _, _, info = env.step(ex.act(env.view()))
            for k, lv in enumerate(LEVELS):
                if got[k] is None and info["coverage"] >= lv:
                    got[k] = t + 1
            if got[-1] is not None:
                break
        row["steps"][name] = got
        row["wall_s"][name] = round(time.perf_counter() - t0, 3)
    if "bound" not in row:
        env = _env(a)
        _reset(a, env, seed)
        vis = visibility(env.world.occupied, env.world.grid, env.cfg.lidar_range,
                         env.cfg.lidar_beams)
        row["bound"] = lower_bound(vis, ~env.world.occupied, env.cell, LEVELS[-1])
    return row


def _steps(rows: list[dict], name: str, k: int = -1) -> np.ndarray:
    return np.array([np.inf if r["steps"][name][k] is None else r["steps"][name][k]
                     for r in rows], dtype=float)


def table(rows: list[dict], names: list[str]) -> tuple[dict, str]:
    """Summary per explorer and the markdown table."""
    ref = "oracle" if "oracle" in names else None
    out: dict = {}
    o = _steps(rows, ref) if ref else None
    for name in names:
        v = _steps(rows, name)
        q = quartiles(v)
        s = {"steps_to_0.95": q, "never": int(np.sum(~np.isfinite(v))),
             "steps_to_0.9": quartiles(_steps(rows, name, 1))["median"],
             "steps_to_0.8": quartiles(_steps(rows, name, 0))["median"],
             "wall_s_per_world": float(np.mean([r["wall_s"][name] for r in rows]))}
        if ref and q["median"] is not None and quartiles(o)["median"]:
            s["ratio_to_oracle"] = q["median"] / quartiles(o)["median"]
            s["paired_ratio_median"] = float(np.median(v / o))
        out[name] = s
    b = np.array([r["bound"] for r in rows], dtype=float)
    out["lower_bound"] = {"steps_to_0.95": quartiles(b)}
    lines = ["| explorer | steps to 95 % (median) | q1 - q3 | never | to 90 % | to 80 % | "
             "ratio to oracle (medians) | median per-world ratio | wall s / world |",
             "|---|---|---|---|---|---|---|---|---|"]

    def fmt(x, p=0):
        return "-" if x is None or not np.isfinite(x) else f"{x:.{p}f}"

    for name in names:
        s = out[name]
        q = s["steps_to_0.95"]
        lines.append(f"| `{name}` | {fmt(q['median'])} | {fmt(q['q1'])} - {fmt(q['q3'])} | "
                     f"{s['never']} | {fmt(s['steps_to_0.9'])} | {fmt(s['steps_to_0.8'])} | "
                     f"{fmt(s.get('ratio_to_oracle'), 3)} | "
                     f"{fmt(s.get('paired_ratio_median'), 3)} | "
                     f"{s['wall_s_per_world']:.1f} |")
    qb = out["lower_bound"]["steps_to_0.95"]
    ratio = (qb["median"] / quartiles(o)["median"]) if ref else None
    lines.append(f"| lower bound | {fmt(qb['median'])} | {fmt(qb['q1'])} - {fmt(qb['q3'])} | "
                 f"- | - | - | {fmt(ratio, 3)} | - | - |")
    return out, "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--explorers", default="utility,tour,oracle")
    p.add_argument("--worlds", default="777000:777100", help="seeds FIRST:END (end exclusive)")
    p.add_argument("--size", type=int, nargs=2, default=(50, 50))
    p.add_argument("--obstacles", type=int, default=45)
    p.add_argument("--kind", choices=("forest", "indoor"), default="forest",
                   help="forest: the random circles; indoor: a generated floor plan per seed")
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args(argv)
    a.explorers = [n.strip() for n in a.explorers.split(",") if n.strip()]
    first, _, end = a.worlds.partition(":")
    seeds = list(range(int(first), int(end)))
    a.out.mkdir(parents=True, exist_ok=True)
    part = a.out / "worlds.jsonl"  # resumable: one world per line, the latest line wins
    done: dict[int, dict] = {}
    if part.exists():
        for line in part.read_text().splitlines():
            r = json.loads(line)
            done[r["seed"]] = r
    todo = [s for s in seeds if not all(n in done.get(s, {"steps": {}})["steps"]
                                        for n in a.explorers)]
    with part.open("a") as f:
        jobs = [(a, s, done.get(s)) for s in todo]
        it = (mp.get_context("fork").Pool(a.workers).imap_unordered(world_row, jobs)
              if a.workers > 1 and len(jobs) > 1 else map(world_row, jobs))
        for r in it:
            done[r["seed"]] = r
            f.write(json.dumps(r) + "\n")
            f.flush()
            print(f"world {r['seed']}: {r['steps']} bound {r['bound']} ({len(done)}/"
                  f"{len(seeds)})", flush=True)
    rows = [done[s] for s in seeds]
    summary, md = table(rows, a.explorers)
    what = "floor plans" if a.kind == "indoor" else f"{a.obstacles} circles"
    head = (f"Worlds {seeds[0]}-{seeds[-1]} ({len(seeds)}), {a.size[0]} x {a.size[1]} cells, "
            f"{what}, budget {a.steps} steps.\n\n")
    (a.out / "table.md").write_text(head + md)
    (a.out / "table.json").write_text(json.dumps(
        {"seeds": [seeds[0], seeds[-1]], "kind": a.kind, "size": list(a.size),
         "obstacles": a.obstacles,
         "steps": a.steps, "summary": summary, "worlds": rows}, indent=1) + "\n")
    print(head + md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
