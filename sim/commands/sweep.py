"""``trailblaze sweep``: many physics runs (scenarios x seeds) in parallel, one results table."""

from __future__ import annotations

import argparse
import sys
from typing import Any

HELP = "many physics runs (scenarios x seeds) in parallel, one results table"
DESCRIPTION = """\
Run every SCENARIO x seed (the seed replaces the scenario's own) on local worker processes,
or on Ray (--backend ray: a local Ray instance, or the cluster at --address). Results stream
into DIR/results.csv (one row per run) and DIR/runs/<scenario>/<seed>.json; DIR/summary.json
holds medians and IQRs per scenario. Resumable: running the same command again skips the
runs already finished (interrupted ones run again). One failing run never stops the others.
Ctrl-C / SIGTERM: runs in flight finish their current move and are recorded as interrupted;
a second signal stops at once.

exit codes: 0 every run ended (target reached, budget spent or fell: the table says which),
1 a run failed (status error), 2 bad input, 130 interrupted.
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "sweep", help=HELP, description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="scenario YAML files")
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
    p.add_argument("--explorer", metavar="E",
                   help="sga | sga-paper | frontier | random | a checkpoint path")
    p.add_argument("--locomotion", choices=("legged", "planar"), help="override locomotion")
    p.add_argument("--greedy", action="store_true", help="learned policies act greedily")
    p.add_argument("--max-decisions", type=int, metavar="N", help="override the decision budget")
    p.add_argument("--retry-errors", action="store_true",
                   help="also re-run runs whose stored status is error")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def run(args: argparse.Namespace) -> int:
    from trailblaze.sim.errors import InputError
    from trailblaze.sim.run.sweep import field_overrides, parse_seeds, plan, run_sweep

    seeds = parse_seeds(args.seeds)
    if args.workers is not None and args.workers < 1:
        raise InputError(f"must be >= 1, got {args.workers}", field="--workers")
    if args.address and args.backend != "ray":
        raise InputError("only with --backend ray", field="--address")
    changes = field_overrides(args.explorer, args.locomotion, args.max_decisions, args.greedy)
    specs = plan(args.scenarios, seeds, changes, args.out, recordings=args.recordings)
    outcome = run_sweep(specs, args.out, backend=args.backend, workers=args.workers,
                        address=args.address, retry_errors=args.retry_errors,
                        progress=not args.no_progress)
    st = {k: v for k, v in _counts(outcome.rows).items() if v}
    sys.stderr.write(
        f"sweep: {len(outcome.rows)}/{len(specs)} runs with results ({outcome.skipped} reused, "
        f"{outcome.ran} run, {outcome.not_run} not run) in {outcome.wall_time_s:.1f} s; "
        + ", ".join(f"{k} {v}" for k, v in st.items())
        + ("; interrupted: run the same command again to resume" if outcome.interrupted else "")
        + f"\ntable: {args.out}/results.csv\nsummary: {args.out}/summary.json\n"
    )
    return outcome.exit_code


def _counts(rows: list[dict[str, Any]]) -> dict[str, int]:
    out: dict[str, int] = {}
    for r in rows:
        out[r["status"]] = out.get(r["status"], 0) + 1
    return out
