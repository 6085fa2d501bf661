"""``trailblaze validate``: the pre-hardware gate, a suite of physics runs judged by criteria."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path
from typing import Any

from trailblaze import console
from trailblaze.sim.errors import InputError

log = console.logger(__name__)

HELP = "pre-hardware gate: a suite of physics runs, pass / fail by criteria, a report"
DESCRIPTION = """\
Run EXPLORER (a name or a checkpoint path) through every run of a validation suite (a YAML
file, or a shipped suite's name; default: the shipped `default` suite: the paper's lab
arenas legged, the nominal forest planar for a bounded number of decisions) on the sweep
machinery, judge each run against the suite's criteria (zero collisions, zero falls,
minimum coverage...) and write DIR/report.md and DIR/report.html: the verdict first, then
coverage curves, collisions and falls, the worst run's path, every run, the provenance.
Resumable like `trailblaze sweep`: the same command again reuses the finished runs in DIR.
Suite format and criteria: docs/VALIDATE.md.

exit codes: 0 every criterion holds, 1 a criterion does not (the report says which, in which
runs), 2 bad input, 130 interrupted (the report written so far is partial).
"""
EXAMPLES = """\
examples:
  trailblaze validate frontier                                  the default suite, runs/validate
  trailblaze validate sga --out runs/gate-sga --workers 2
  trailblaze validate runs/train-sga/policy.pt --suite my_suite.yaml
  trailblaze validate random --out runs/gate-random             exits 1: the report says why
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "validate", help=HELP, description=DESCRIPTION, epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("explorer", metavar="EXPLORER",
                   help="an explorer name (trailblaze run --help lists them) or a checkpoint "
                   "path (*.pt)")
    p.add_argument("--suite", metavar="SUITE", default="default",
                   help="suite YAML file or shipped suite name (default: default)")
    p.add_argument("--out", metavar="DIR", default="runs/validate",
                   help="output folder: runs, recordings, report.md, report.html "
                   "(default runs/validate)")
    p.add_argument("--backend", choices=("process", "ray"), default="process",
                   help="local worker processes (default) or Ray")
    p.add_argument("--workers", type=int, metavar="N",
                   help="parallel runs (default: the CPUs this process may use)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def run(args: argparse.Namespace) -> int:
    from trailblaze.sim.cli.options import explorer_fields
    from trailblaze.sim.gate.report import write_reports
    from trailblaze.sim.gate.suite import load_suite
    from trailblaze.sim.gate.validate import validate

    if args.workers is not None and args.workers < 1:
        raise InputError(f"must be >= 1, got {args.workers}", field="--workers")
    try:
        fields = explorer_fields(args.explorer)
    except InputError as err:
        raise InputError(str(err).split(": ", 1)[-1], field="EXPLORER") from None
    suite = load_suite(args.suite, fields)
    out = Path(args.out)
    command = shlex.join(["trailblaze", "validate", args.explorer, "--suite", args.suite,
                          "--out", args.out, "--backend", args.backend]
                         + (["--workers", str(args.workers)] if args.workers else []))
    runs = sum(len(e.seeds) for e in suite.entries)
    log.info(f"validate: {args.explorer} on suite {suite.model.name} ({runs} runs) -> {out}")
    rep = validate(suite, args.explorer, out, command=command, backend=args.backend,
                   workers=args.workers,
                   progress=not args.no_progress and console.interactive())
    md, page = write_reports(rep, out)
    for f in rep.failures:
        log.info(f"  {f.criterion} in {f.label}: {f.detail}")
    log.info(f"validate: {rep.verdict} ({len(rep.records)} runs judged, {rep.not_run} not run, "
             f"{rep.wall_time_s:.1f} s)\nreport: {page}\n        {md}")
    return rep.exit_code
