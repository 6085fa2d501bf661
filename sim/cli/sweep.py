"""``trailblaze sweep``: many physics runs (scenarios x seeds) in parallel, one results table."""

from __future__ import annotations

import argparse
from typing import Any

from trailblaze import console
from trailblaze.sim.cli.options import add_scenario_options, apply, scenario_changes
from trailblaze.sim.errors import InputError

log = console.logger(__name__)

HELP = "many physics runs (scenarios x seeds) in parallel, one results table"
DESCRIPTION = """\
Run every SCENARIO (a YAML file or a shipped scenario's name) x seed (the seed replaces
the scenario's own; the other options override its fields as in `trailblaze run`) on local
worker processes, or on Ray (--backend ray: a local Ray instance, or the cluster at
--address). Results stream
into DIR/results.csv (one row per run) and DIR/runs/<scenario>/<seed>.json; DIR/summary.json
holds medians and IQRs per scenario. Resumable: running the same command again skips the
runs already finished (interrupted ones run again). One failing run never stops the others.
Ctrl-C / SIGTERM: runs in flight finish their current move and are recorded as interrupted;
a second signal stops at once.

exit codes: 0 every run ended (target reached, budget spent or fell: the table says which),
1 a run failed (status error), 2 bad input, 130 interrupted.
"""
EXAMPLES = """\
examples:
  trailblaze sweep quick --seeds 0:8 --locomotion planar --out runs/quick-sweep
  trailblaze sweep lab_4x5 lab_6x5 --seeds 0:10 --explorer frontier --out runs/lab
  trailblaze sweep quick --seeds 0:8 --explorer my_policy.py:MyPolicy --out runs/mine
  trailblaze sweep nominal --seeds 0:100 --set arena.obstacles.cylinders.count=60
  trailblaze sweep scenarios/nominal.yaml --seeds 0:1000 --backend ray --address HEAD_IP:6379
  trailblaze sweep quick --seeds 0:8 --out runs/quick-sweep   (again: resumes, skips what is done)
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "sweep", help=HELP, description=DESCRIPTION, epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO",
                   help="scenario YAML files or shipped scenario names")
    p.add_argument("--seeds", required=True, metavar="A:B",
                   help="seeds A to B-1 (0:100 = 100 seeds), or a single seed N")
    p.add_argument("--backend", choices=("process", "ray"), default="process",
                   help="local worker processes (default) or Ray")
    p.add_argument("--address", metavar="ADDR",
                   help="Ray cluster address (ray start --head prints it; 'auto' finds a "
                   "local one); default: a new local Ray instance")
    p.add_argument("--workers", type=int, metavar="N",
                   help="parallel runs (default: the CPUs this process may use)")
    p.add_argument("--out", metavar="DIR", default="runs/sweep",
                   help="output folder (default runs/sweep)")
    p.add_argument("--recordings", action="store_true",
                   help="write a Rerun recording per run (DIR/recordings/<scenario>/<seed>.rrd)")
    add_scenario_options(p, seed=False)
    p.add_argument("--retry-errors", action="store_true",
                   help="also re-run runs whose stored status is error")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def run(args: argparse.Namespace) -> int:
    from trailblaze.sim.batch.sweep import parse_seeds, plan, run_sweep
    from trailblaze.sim.scenario.loading import load_scenario, resolve_scenario

    seeds = parse_seeds(args.seeds)
    if args.workers is not None and args.workers < 1:
        raise InputError(f"must be >= 1, got {args.workers}", field="--workers")
    if args.address and args.backend != "ray":
        raise InputError("only with --backend ray", field="--address")
    changes, options = scenario_changes(args)
    if "seed" in changes:
        raise InputError("the seed of each run comes from --seeds", field=options["seed"])
    paths = [resolve_scenario(p) for p in args.scenarios]
    for name, path in zip(args.scenarios, paths, strict=True):  # overrides checked here, so
        apply(load_scenario(path), {**changes, "seed": seeds[0]},  # errors name the option
              {**options, "seed": "--seeds"}, path, file=name)
    specs = plan(paths, seeds, changes, args.out, recordings=args.recordings)
    outcome = run_sweep(specs, args.out, backend=args.backend, workers=args.workers,
                        address=args.address, retry_errors=args.retry_errors,
                        progress=not args.no_progress and console.interactive())
    st = {k: v for k, v in _counts(outcome.rows).items() if v}
    log.info(
        f"sweep: {len(outcome.rows)}/{len(specs)} runs with results ({outcome.skipped} reused, "
        f"{outcome.ran} run, {outcome.not_run} not run) in {outcome.wall_time_s:.1f} s; "
        + ", ".join(f"{k} {v}" for k, v in st.items())
        + ("; interrupted: run the same command again to resume" if outcome.interrupted else "")
        + f"\ntable: {args.out}/results.csv\nsummary: {args.out}/summary.json"
    )
    return outcome.exit_code


def _counts(rows: list[dict[str, Any]]) -> dict[str, int]:
    out: dict[str, int] = {}
    for r in rows:
        out[r["status"]] = out.get(r["status"], 0) + 1
    return out
