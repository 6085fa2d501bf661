"""``trailblaze validate``: the pre-hardware gate, a suite of physics runs judged by criteria."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path
from typing import Any

from trailblaze import console
from trailblaze.sim.cli.options import EXPLORER_HELP
from trailblaze.sim.errors import InputError

log = console.logger(__name__)

HELP = "pre-hardware gate: a suite of physics runs, pass / fail by criteria, a report"
DESCRIPTION = """\
The go/no-go before the robot: run EXPLORER through every run of a validation suite and
judge each run against the suite's criteria (zero collisions, zero falls, zero stuck runs,
coverage...). The default suite IS the decision: the paper's lab arenas, the hardware-like
scenarios and whole runs of the nominal 50 x 50 m forest, so a policy that only works in
small rooms cannot pass; `--suite quick` is the minute-long smoke test, not a verdict.

EXPLORER is any explorer form:
  utility                      a built-in name (sga, sga-paper, gnn-tour, frontier, utility, ...)
  runs/train/policy.pt         a checkpoint of the learned policy
  runs/sga.onnx                an exported ONNX policy
  my_pkg.policies:Mine         a plugin class or factory in an importable module
  path/to/my_policy.py:Mine    a plugin class or factory in a Python file

Writes DIR/report.md and DIR/report.html: the verdict first; for every failing run its end
reason in words, the robot's own map at the end with the frontiers it left and its path,
the `trailblaze run` line that reproduces it, its recording and a plugin's traceback; then
coverage curves, collisions and falls, every run (min_clearance_m included), the
provenance (sha256 of the explorer's file, the suite and each scenario). A run stored in DIR
is reused only when everything that decides it is identical (scenario sha256 and
overrides, seed, locomotion, the explorer's file sha256, package version); `--fresh`
reuses nothing. One line per finished run on stderr when it is not a terminal (CI logs);
a progress bar on a terminal. Suite format and criteria: docs/VALIDATE.md.

exit codes: 0 every criterion holds, 1 a criterion does not (the report says which, in which
runs), 2 bad input, 130 interrupted (the report written so far is partial).
"""
EXAMPLES = """\
examples:
  trailblaze validate utility                                   the default suite, runs/validate
  trailblaze validate sga --suite quick --out runs/smoke        the minute-long smoke test
  trailblaze validate runs/train-sga/policy.pt --out runs/gate-ckpt --workers 2
  trailblaze validate runs/sga.onnx --out runs/gate-onnx
  trailblaze validate my_pkg.policies:Mine --suite my_suite.yaml
  trailblaze validate my_policy.py:Mine --out runs/gate-mine --fresh
  trailblaze validate random --out runs/gate-random             exits 1: the report says why
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "validate", help=HELP, description=DESCRIPTION, epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("explorer", metavar="EXPLORER",
                   help=EXPLORER_HELP)
    p.add_argument("--suite", metavar="SUITE", default="default",
                   help="suite YAML file or shipped suite name: default (the go/no-go), "
                   "quick (smoke test), hardware (default: default)")
    p.add_argument("--out", metavar="DIR", default="runs/validate",
                   help="output folder: runs, recordings, report.md, report.html "
                   "(default runs/validate)")
    p.add_argument("--backend", choices=("process", "ray"), default="process",
                   help="local worker processes (default) or Ray")
    p.add_argument("--workers", type=int, metavar="N",
                   help="parallel runs (default: the CPUs this process may use)")
    p.add_argument("--fresh", action="store_true",
                   help="run everything again, reusing no run stored in DIR")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar (one line per finished run instead; -q: none)")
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
                         + (["--workers", str(args.workers)] if args.workers else [])
                         + (["--fresh"] if args.fresh else []))
    runs = sum(len(e.seeds) for e in suite.entries)
    log.info(f"validate: {args.explorer} on suite {suite.model.name} ({runs} runs) -> {out}")
    bar = not args.no_progress and console.interactive()
    lines = None if bar else log.info
    rep = validate(suite, args.explorer, out, command=command, backend=args.backend,
                   workers=args.workers, progress=bar, fresh=args.fresh, lines=lines)
    md, page = write_reports(rep, out)
    for f in rep.failures:
        log.info(f"  {f.criterion} in {f.label}: {f.detail}")
    for r in rep.failing()[:10]:
        log.info(f"  {r.label} seed {r.seed}: {r.end_reason}\n    reproduce: {r.reproduce}")
    log.info(f"validate: {rep.verdict} ({len(rep.records)} runs judged, {rep.reused} reused, "
             f"{rep.not_run} not run, {rep.wall_time_s:.1f} s)\nreport: {page}\n        {md}")
    return rep.exit_code
