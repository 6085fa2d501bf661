"""``trailblaze study robustness``: explorers x sensing-noise and drift levels x seeds, one
resumable sweep, a table (``study.md``), ``study.json`` and one figure per axis."""

from __future__ import annotations

import argparse
import os
import shlex
from pathlib import Path
from typing import Any

from trailblaze import console
from trailblaze.sim.cli.options import LOCOMOTION_CHOICES, scenario_changes
from trailblaze.sim.errors import InputError

log = console.logger(__name__)

HELP = "robustness study: coverage, collisions, falls, pose error against noise and drift"
DESCRIPTION = """\
The realism counterpart of the paper's Fig. rob. Runs every explorer (--explorers) on one
scenario, at every seed, under each sensing condition of two axes, both starting at the ideal
reference (exact LiDAR, ground-truth pose; its runs are shared):

  lidar         range noise std in metres (--lidar-levels), with beam dropout of half the
                std per metre (0.02 m -> 1 %, 0.1 m -> 5 %)
  localization  `noisy` pose (0.02 m noise) with a drift rate in metres per square-root
                metre walked (--localization-levels; 0.1: 0.2 m after 4 m), and
                `odometry` (dead reckoning, drifting)

Per condition and explorer, medians and quartiles over seeds of coverage, decisions,
collision events, pose error (each run's median), minimum clearance, and the falls. Writes
DIR/study.json, DIR/study.md (tables) and DIR/robustness_<axis>.png (one line per explorer
with its IQR band); the runs are a sweep's (DIR/runs/, DIR/results.csv): running the same
command again skips what finished, Ctrl-C keeps it and writes the report of what is there.
The defaults are the full study (nominal forest, planar, 20 seeds, five explorers: hours on
a few cores); a smaller one keeps the same command with fewer seeds or --max-decisions.

exit codes: 0 every run ended, 1 a run failed (status error), 2 bad input, 130 interrupted.
"""
EXAMPLES = """\
examples:
  trailblaze study robustness                           the full study -> runs/study-robustness
  trailblaze study robustness --seeds 0:2 --max-decisions 80 --figures docs    docs/RESULTS.md's
  trailblaze study robustness --axes localization --explorers sga,frontier --seeds 0:5
  trailblaze study robustness --scenario quick --lidar-levels 0,0.1 --localization-levels 0.1
  trailblaze study robustness --locomotion legged --scenario lab_6x5 --seeds 0:10
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    from trailblaze.sim.study.robustness import (
        AXES,
        DEFAULT_EXPLORERS,
        DEFAULT_LIDAR_LEVELS,
        DEFAULT_LOCALIZATION_LEVELS,
    )

    p = subparsers.add_parser(
        "study", help=HELP, description=DESCRIPTION, epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("kind", choices=("robustness",), help="which study (robustness)")
    p.add_argument("--scenario", default="nominal", metavar="S",
                   help="scenario YAML file or shipped name (default nominal)")
    p.add_argument("--seeds", default="0:20", metavar="A:B",
                   help="seeds A to B-1 per condition and explorer (default 0:20)")
    p.add_argument("--explorers", default=",".join(DEFAULT_EXPLORERS), metavar="E,E",
                   help=f"shipped explorer names (default {','.join(DEFAULT_EXPLORERS)})")
    p.add_argument("--axes", default=",".join(AXES), metavar="A,A",
                   help=f"axes to run (default {','.join(AXES)})")
    p.add_argument("--lidar-levels", default=DEFAULT_LIDAR_LEVELS, metavar="X,X",
                   help=f"LiDAR noise std levels, m, in [0, 1] (default {DEFAULT_LIDAR_LEVELS})")
    p.add_argument("--localization-levels", default=DEFAULT_LOCALIZATION_LEVELS,
                   metavar="X,X", help="noisy drift levels, m per square-root m walked, "
                   "in [0, 1], and/or "
                   f"odometry (default {DEFAULT_LOCALIZATION_LEVELS})")
    p.add_argument("--locomotion", choices=LOCOMOTION_CHOICES, default="planar",
                   help="locomotion of every run (default planar)")
    p.add_argument("--max-decisions", type=int, metavar="N", help="override the decision budget")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="set_fields",
                   help="override any other scenario field of every run, as in `trailblaze "
                   "run` (repeatable): --set arena.size_m=[25,25]")
    p.add_argument("--workers", type=int, metavar="N",
                   help="parallel runs (default: the CPUs this process may use)")
    p.add_argument("--out", metavar="DIR", default="runs/study-robustness",
                   help="output folder (default runs/study-robustness)")
    p.add_argument("--figures", metavar="DIR",
                   help="also write the figures (robustness_<axis>.png) to DIR, e.g. docs")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _changes(args: argparse.Namespace) -> dict[str, Any]:
    ns = argparse.Namespace(set_fields=args.set_fields, explorer=None, greedy=False,
                            locomotion=args.locomotion, max_decisions=args.max_decisions)
    changes, _ = scenario_changes(ns)
    for k in changes:
        if k == "seed" or k == "name" or k.startswith(("explorer", "robot.lidar.noise_std_m",
                                                       "robot.lidar.dropout",
                                                       "robot.localization")):
            raise InputError("set by the study itself (--seeds, --explorers, the levels)",
                             field=f"--set {k}")
    return changes


def _command(args: argparse.Namespace) -> str:
    """The study's command line with every option spelled out (what study.json records)."""
    words = ["trailblaze", "study", args.kind, "--scenario", args.scenario, "--seeds", args.seeds,
             "--explorers", args.explorers, "--axes", args.axes, "--lidar-levels",
             args.lidar_levels, "--localization-levels", args.localization_levels,
             "--locomotion", args.locomotion]
    if args.max_decisions is not None:
        words += ["--max-decisions", str(args.max_decisions)]
    for kv in args.set_fields:
        words += ["--set", kv]
    return shlex.join(words + ["--out", args.out])


def run(args: argparse.Namespace) -> int:
    import time

    from trailblaze.sim.batch.plan import parse_seeds
    from trailblaze.sim.batch.sweep import run_sweep
    from trailblaze.sim.scenario.loading import load_scenario, resolve_scenario
    from trailblaze.sim.study.report import plot_axis, write_report
    from trailblaze.sim.study.robustness import (
        Study,
        collect,
        lidar_axis,
        localization_axis,
        parse_axes,
        parse_explorers,
        write_study,
    )

    seeds = list(parse_seeds(args.seeds))
    explorers = parse_explorers(args.explorers)
    axes = parse_axes(args.axes)
    builders = {"lidar": lambda: lidar_axis(args.lidar_levels),
                "localization": lambda: localization_axis(args.localization_levels)}
    built = {a: builders[a]() for a in axes}
    if args.workers is not None and args.workers < 1:
        raise InputError(f"must be >= 1, got {args.workers}", field="--workers")
    if args.max_decisions is not None and args.max_decisions < 1:
        raise InputError(f"must be >= 1, got {args.max_decisions}", field="--max-decisions")
    path = resolve_scenario(args.scenario)
    study = Study(str(path), load_scenario(path).name, built, explorers, seeds, _changes(args))
    specs = study.specs(args.out)
    command = _command(args)
    log.info(f"study: {len(study.conditions())} conditions x {len(explorers)} explorers x "
             f"{len(seeds)} seeds = {len(specs)} runs on {study.scenario} -> {args.out}")
    t0 = time.perf_counter()
    outcome = run_sweep(specs, args.out, workers=args.workers,
                        progress=not args.no_progress and console.interactive())
    data = collect(study, specs, args.out, command=command,
                   wall_time_s=time.perf_counter() - t0, interrupted=outcome.interrupted,
                   load=os.getloadavg(), reused=outcome.skipped)
    files = [write_study(data, args.out), *write_report(data, Path(args.out))]
    if args.figures:
        files += [plot_axis(data, a, Path(args.figures) / f"robustness_{a}.png")
                  for a in data["axes"]]
    log.info(f"study: {data['runs_with_results']}/{len(specs)} runs with results "
             f"({outcome.skipped} reused) in {outcome.wall_time_s:.1f} s"
             + ("; interrupted: run the same command again to resume"
                if outcome.interrupted else "")
             + "".join(f"\n  {f}" for f in files))
    return outcome.exit_code
