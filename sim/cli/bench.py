"""``trailblaze bench``: throughput figures of every part that exists, as text or JSON."""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
from pathlib import Path

from trailblaze import console
from trailblaze.sim.errors import InputError

log = console.logger(__name__)

HELP = """Measure throughput on this machine, one core (torch and BLAS set to one thread).

Figures (docs/DESIGN.md names): grid_env_steps_per_s, decision_latency_ms, physics_steps_per_s,
lidar_scan_ms, real_time_factor_legged, real_time_factor_planar, the whole-run figures
real_time_factor_run_legged / _planar (with and without a recording) and their ratios to the
parts (run_over_bench_legged / _planar), and more. Record them in docs/BENCHMARKS.md with the
command that produced them. --compare prints each figure beside a stored --json run: the
ratio now / then and the speed-up (above 1: better, whichever way the figure points).
"""
EXAMPLES = """\
examples:
  trailblaze bench                 all parts, a readable table
  trailblaze bench --json          one flat JSON object
  trailblaze bench --only grid     just the grid-world figures
  trailblaze bench --only train    PPO training throughput (a few minutes; not in the default)
  trailblaze bench --only runs     whole nominal runs, legged and planar, recorded and not
  trailblaze bench --json > base.json       store a run, change something, then:
  trailblaze bench --compare base.json      each figure beside the stored one, with ratios
"""

# (part name, module, function) — a part whose module is missing is skipped.
PARTS = (
    ("grid", "trailblaze.policy.evaluation.benchmarks", "run_all"),
    ("world", "trailblaze.sim.bench.world", "world_benchmarks"),
    ("locomotion", "trailblaze.sim.bench.locomotion", "locomotion_benchmarks"),
    ("runs", "trailblaze.sim.bench.runs", "run_benchmarks"),
    ("train", "trailblaze.policy.evaluation.benchmarks", "training_benchmarks"),
)
DEFAULT_PARTS = ("grid", "world", "locomotion", "runs")
"""Parts run without --only; ``train`` (a few minutes of PPO) runs only when named."""


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("bench", help="throughput figures", description=HELP, epilog=EXAMPLES,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--only", choices=[n for n, _, _ in PARTS], action="append",
                   help="run only these parts (repeatable)")
    p.add_argument("--quick", action="store_true", help="shorter runs, noisier figures")
    p.add_argument("--compare", metavar="BASELINE.json",
                   help="also print each figure's ratio to this stored `bench --json` output")
    return p


def direction(name: str) -> int:
    """+1 where a higher figure is better (rates ``..._per_s...``, real-time factors, the
    run-over-bench and recorded-over-unrecorded ratios), -1 where lower is (latencies, a
    ``ms`` in the name), 0 for the rest (counts, errors, move times: not speeds)."""
    if "ms" in name.split("_"):
        return -1
    if "per_s" in name or name.startswith(("real_time_factor", "run_over_", "recorded_over_")):
        return 1
    return 0


def load_baseline(path: str) -> dict[str, float]:
    """The figures of a stored ``bench --json`` run; InputError naming the file otherwise."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as err:
        raise InputError(f"{path}: cannot read --compare file ({err.strerror})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(f"{path}: --compare file is not JSON ({err})") from None
    if not isinstance(data, dict) or not data:
        raise InputError(f"{path}: --compare file must be a `trailblaze bench --json` object "
                         "of figure: number")
    for k, v in data.items():
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise InputError(f"{path}: figure {k!r} must be a number, got {v!r}")
    return {k: float(v) for k, v in data.items()}


def comparison(now: dict[str, float], base: dict[str, float]) -> list[dict[str, object]]:
    """One row per figure in both: baseline, now, ratio now / baseline, speed-up (ratio for
    higher-is-better figures, its inverse for lower-is-better; None for neither)."""
    rows: list[dict[str, object]] = []
    for k, v in now.items():
        if k not in base:
            continue
        b = base[k]
        ratio = v / b if b else (1.0 if v == b else math.inf)
        d = direction(k)
        speed = None if d == 0 else (ratio if d > 0 else (1.0 / ratio if ratio else math.inf))
        rows.append({"figure": k, "baseline": b, "now": v, "ratio": ratio, "speedup": speed})
    return rows


def _num(v: object) -> str:
    return "-" if v is None else f"{v:.4g}"


def run(args: argparse.Namespace) -> int:
    base = load_baseline(args.compare) if getattr(args, "compare", None) else None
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
    from trailblaze.sim.bench.runs import run_ratios

    figures.update(run_ratios(figures))
    if base is not None:
        rows = comparison(figures, base)
        if args.json:
            print(json.dumps({"figures": figures, "compare": rows}, indent=2))
            return 0
        width = max((len(str(r["figure"])) for r in rows), default=10)
        print(f"{'figure':<{width}}  {'baseline':>10}  {'now':>10}  {'now/base':>8}  speed-up")
        for r in rows:
            print(f"{r['figure']:<{width}}  {_num(r['baseline']):>10}  {_num(r['now']):>10}  "
                  f"{_num(r['ratio']):>8}  {_num(r['speedup'])}")
        missing = sorted(set(base) - set(figures))
        if missing:
            log.info(f"not measured this time: {', '.join(missing)}")
        return 0
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        width = max(map(len, figures), default=10)
        for k, v in figures.items():
            print(f"{k:<{width}}  {v:.4g}" if isinstance(v, float) else f"{k:<{width}}  {v}")
    return 0
