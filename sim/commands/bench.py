"""``trailblaze bench``: throughput figures of every part that exists, as text or JSON."""

from __future__ import annotations

import argparse
import importlib
import json
import os

from trailblaze import console

log = console.logger(__name__)

HELP = """Measure throughput on this machine, one core (torch and BLAS set to one thread).

Figures (docs/DESIGN.md names): grid_env_steps_per_s, decision_latency_ms, physics_steps_per_s,
lidar_scan_ms, real_time_factor_legged, real_time_factor_planar, and more. Record them in
docs/BENCHMARKS.md with the command that produced them.
"""
EXAMPLES = """\
examples:
  trailblaze bench                 all parts, a readable table
  trailblaze bench --json          one flat JSON object
  trailblaze bench --only grid     just the grid-world figures
  trailblaze bench --only train    PPO training throughput (a few minutes; not in the default)
"""

# (part name, module, function) — a part whose module is missing is skipped.
PARTS = (
    ("grid", "trailblaze.policy.evaluation.benchmarks", "run_all"),
    ("world", "trailblaze.sim.bench.world", "world_benchmarks"),
    ("locomotion", "trailblaze.sim.bench.locomotion", "locomotion_benchmarks"),
    ("train", "trailblaze.policy.evaluation.benchmarks", "training_benchmarks"),
)
DEFAULT_PARTS = ("grid", "world", "locomotion")
"""Parts run without --only; ``train`` (a few minutes of PPO) runs only when named."""


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("bench", help="throughput figures", description=HELP, epilog=EXAMPLES,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--only", choices=[n for n, _, _ in PARTS], action="append",
                   help="run only these parts (repeatable)")
    p.add_argument("--quick", action="store_true", help="shorter runs, noisier figures")
    return p


def run(args: argparse.Namespace) -> int:
    if not args.only or "train" not in args.only:
        # One BLAS/OpenMP thread for the single-thread figures. Not with ``train``: its updates
        # use two torch threads, and OpenMP started at one thread then raised to two spins
        # badly whenever the cores are shared.
        os.environ.setdefault("OMP_NUM_THREADS", "1")
    import torch

    torch.set_num_threads(1)
    figures: dict[str, float] = {}
    for name, module, fn in PARTS:
        if (args.only and name not in args.only) or (not args.only and name not in DEFAULT_PARTS):
            continue
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as err:
            if err.name == module:
                continue
            raise
        func = getattr(mod, fn)
        log.info(f"[{name}] measuring ...")
        kwargs = {"quick": True} if args.quick and "quick" in func.__code__.co_varnames else {}
        figures.update(func(**kwargs))
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        width = max(map(len, figures), default=10)
        for k, v in figures.items():
            print(f"{k:<{width}}  {v:.4g}" if isinstance(v, float) else f"{k:<{width}}  {v}")
    return 0
