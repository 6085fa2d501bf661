"""``trailblaze margin``: the largest value of one scenario field at which the gate holds."""

from __future__ import annotations

import argparse
import json
import shlex
from pathlib import Path
from typing import Any

from trailblaze import console
from trailblaze.sim.cli.options import EXPLORER_HELP
from trailblaze.sim.errors import InputError

log = console.logger(__name__)

HELP = "margin to failure: bisect one scenario field over whole runs with the gate's criteria"
DESCRIPTION = """\
Find, by bisection over whole physics runs, the largest value of one scenario field (--vary
KEY=LO:HI) at which EXPLORER still meets the gate's criteria on every seed of --seeds: the
criteria, and the overrides (locomotion, decision budget...), of the --suite entry that runs
--scenario (default suite: hardware), else the suite's own criteria. LO must pass and HI
fail for a margin in between; LO > HI searches downwards (friction). A [min, max] field
(randomize.friction) is set to [v, v]. Writes DIR/margin.json (key, lo, hi, passes_up_to,
fails_at, levels: the runs of each value) and DIR/margin.png; the runs' summaries under
DIR/levels/ are reused by the same command again. Put DIR under a validate report's folder
as DIR/margins/NAME and `trailblaze validate` shows it in the report.

exit codes: 0 the search completed (margin.json says where it ended), 2 bad input,
130 interrupted.
"""
EXAMPLES = """\
examples:
  trailblaze margin utility --scenario realism/hardware_like --vary robot.actuation.latency_s=0:0.12
  trailblaze margin utility --scenario realism/hardware_like --seeds 0:3 \\
      --vary randomize.push.velocity_mps=0:1.5 --out runs/validate/margins/push
  trailblaze margin utility --scenario realism/hardware_like --vary randomize.friction=1.0:0.1
  trailblaze margin utility --scenario realism/hardware_like --set robot.controller=mpc \\
      --vary robot.actuation.latency_s=0:0.12 --out runs/margin-mpc
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "margin", help=HELP, description=DESCRIPTION, epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("explorer", metavar="EXPLORER",
                   help=EXPLORER_HELP)
    p.add_argument("--scenario", metavar="S", required=True,
                   help="scenario YAML file or shipped scenario name")
    p.add_argument("--seeds", metavar="A:B", default="0:3",
                   help="seeds of every level (default 0:3)")
    p.add_argument("--vary", metavar="KEY=LO:HI", required=True,
                   help="the scenario field (dotted path) and the interval searched")
    p.add_argument("--suite", metavar="SUITE", default="hardware",
                   help="whose criteria judge a level (default: hardware)")
    p.add_argument("--tolerance", type=float, metavar="T",
                   help="stop when the pass / fail values are this close (default |HI-LO|/16)")
    p.add_argument("--out", metavar="DIR", default="runs/margin",
                   help="output folder (default runs/margin)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="set_fields",
                   help="override a scenario field at every level, the value read as YAML "
                   "(repeatable; over the suite entry's overrides): --set robot.controller=mpc")
    return p


def run(args: argparse.Namespace) -> int:
    from trailblaze.resources import shipped_scenarios
    from trailblaze.sim.batch.plan import parse_seeds
    from trailblaze.sim.cli.options import explorer_fields
    from trailblaze.sim.gate.margin import (
        MarginTask,
        check_task,
        find_margin,
        parse_vary,
        plot_margin,
        sentence,
    )
    from trailblaze.sim.gate.suite import load_suite
    from trailblaze.sim.scenario.loading import apply_options, load_scenario, parse_set

    key, lo, hi = parse_vary(args.vary)
    seeds = parse_seeds(args.seeds)
    try:
        fields = explorer_fields(args.explorer)
    except InputError as err:
        raise InputError(str(err).split(": ", 1)[-1], field="EXPLORER") from None
    shipped = shipped_scenarios()
    path = Path(args.scenario) if Path(args.scenario).is_file() else shipped.get(args.scenario)
    if path is None:
        raise InputError(f"{args.scenario!r} is no file and no shipped scenario; shipped: "
                         f"{', '.join(shipped)}", field="--scenario")
    tol = args.tolerance if args.tolerance is not None else abs(hi - lo) / 16
    if not tol > 0:
        raise InputError(f"must be > 0, got {args.tolerance}", field="--tolerance")
    suite = load_suite(args.suite, fields)
    entry = next((e for e in suite.entries
                  if e.scenario_path.resolve() == Path(path).resolve()), None)
    overrides = dict(entry.overrides) if entry is not None else dict(fields)
    sets = parse_set(args.set_fields)
    if key in sets:
        raise InputError(f"{key} is the field --vary searches", field=f"--set {key}")
    apply_options(load_scenario(path), sets, {k: f"--set {k}" for k in sets})
    overrides.update(sets)
    criteria = entry.criteria if entry is not None else suite.model.criteria
    label = entry.label if entry is not None else Path(path).stem
    task = MarginTask(Path(path).resolve(), key, lo, hi, seeds, overrides, criteria, label, tol)
    check_task(task)
    out = Path(args.out)
    log.info(f"margin: {key} over [{lo:g}, {hi:g}] on {label} seeds {args.seeds} "
             f"(criteria of suite {suite.model.name}) -> {out}")
    doc = find_margin(task, out, log.info)
    doc["explorer"] = args.explorer
    doc["suite"] = suite.model.name
    doc["command"] = shlex.join(["trailblaze", "margin", args.explorer, "--scenario",
                                 args.scenario, "--seeds", args.seeds, "--vary", args.vary,
                                 "--suite", args.suite, "--out", args.out]
                                + [f"--set={kv}" for kv in args.set_fields]
                                + (["--tolerance", str(args.tolerance)]
                                   if args.tolerance is not None else []))
    (out / "margin.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    plot_margin(doc, out / "margin.png")
    log.info(f"margin: {sentence(doc)}\n        {out / 'margin.json'}, {out / 'margin.png'}")
    return 0
