"""``trailblaze inspect``: a run's summary read back from its recording alone (no re-run)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from trailblaze.sim.errors import InputError

HELP = "print the summary stored in a recording (.rrd)"
EXAMPLES = """\
examples:
  trailblaze inspect runs/quick/run.rrd            the summary as a table
  trailblaze inspect runs/quick/run.rrd --json     the summary JSON, as the run wrote it
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "inspect", help=HELP,
        description="Print the summary of a run from its Rerun recording alone: the same "
        "figures as the run's summary JSON. A table, or the JSON with --json.",
        epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("rrd", metavar="RUN.rrd", help="recording written by trailblaze run")
    p.add_argument("--json", action="store_true", help="print the summary JSON")
    return p


def run(args: argparse.Namespace) -> int:
    from trailblaze.sim.run.recording import read_summary

    try:
        summary = read_summary(args.rrd)
    except FileNotFoundError:
        raise InputError("no such file", file=args.rrd) from None
    except ValueError as err:
        raise InputError(str(err).splitlines()[0], file=args.rrd) from None
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(table(summary))
    return 0


def table(summary: dict[str, Any]) -> str:
    """Two aligned columns, one row per figure; lists and nested objects shortened."""
    rows = []
    for k, v in summary.items():
        if k == "scenario_effective":
            v = "the scenario as run (see --json)"
        elif k == "coverage_at_decision":
            tail = ", ".join(f"{x:.3f}" for x in v[-5:])
            v = f"{len(v)} values, last: {tail}" if v else "none"
        elif isinstance(v, float):
            v = f"{v:.6g}"
        elif isinstance(v, dict):
            v = ", ".join(f"{a}={b}" for a, b in v.items())
        rows.append((k, str(v)))
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)
