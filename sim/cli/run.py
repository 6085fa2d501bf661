"""``trailblaze run``: one headless physics run of a scenario, with summary JSON and recording."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from trailblaze import console
from trailblaze.sim.cli.options import add_scenario_options, apply, scenario_changes
from trailblaze.sim.errors import InputError

log = console.logger(__name__)
HELP = "one headless physics run of a scenario (a file or a shipped name)"
DESCRIPTION = """\
Run one scenario on the simulated quadruped: LiDAR scan -> occupancy map -> explorer ->
safety filter -> walk to the next cell, until the coverage target, the decision / sim-time
budget, a fall or Ctrl-C (the current move is finished, then summary and recording are
written). Writes the summary JSON and a Rerun recording (open it with `rerun FILE.rrd`).
SCENARIO is a YAML file or the name of a shipped scenario (`trailblaze scenarios` lists them).

exit codes: 0 target reached or budget spent (the summary says which), 1 the robot fell or
the run failed, 2 bad input, 130 interrupted.

scenario fields: see docs/SCENARIOS.md, or print the JSON schema with --schema.
"""
EXAMPLES = """\
examples:
  trailblaze run quick                                   a shipped scenario, by name
  trailblaze run scenarios/nominal.yaml --max-decisions 200 --rrd runs/n200.rrd
  trailblaze run quick --explorer frontier --locomotion planar --seed 3
  trailblaze run quick --explorer my_policy.py:MyPolicy    your own explorer (docs/PLUGINS.md)
  trailblaze run quick --set arena.obstacles.cylinders.count=5 --set robot.lidar.range_m=4
  trailblaze run quick --json > summary.json             the summary JSON on stdout
  trailblaze run quick --spawn                           watch it live in a new Rerun viewer
  trailblaze run quick --connect rerun+http://127.0.0.1:9876/proxy   live, to a running viewer
  trailblaze run --schema                                every scenario field (JSON schema)
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "run", help=HELP, description=DESCRIPTION, epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", nargs="?", metavar="SCENARIO",
                   help="scenario YAML file, or a shipped scenario's name (quick, nominal, ...)")
    p.add_argument("--rrd", metavar="P", help="recording path (default runs/<name>/run.rrd, "
                   "or the scenario's recording.path)")
    p.add_argument("--summary", metavar="P.json",
                   help="summary path (default: next to the recording, summary.json)")
    add_scenario_options(p)
    p.add_argument("--spawn", action="store_true", help="also stream the run live to a new "
                   "native Rerun viewer (needs a display)")
    p.add_argument("--connect", metavar="URL", help="also stream the run live to the Rerun "
                   "viewer or gRPC server at URL (rerun+http://HOST:PORT/proxy)")
    p.add_argument("--json", action="store_true",
                   help="also print the summary JSON to stdout (nothing else goes there)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--schema", action="store_true",
                   help="print the scenario JSON schema (every field, documented) and exit")
    return p


def run(args: argparse.Namespace) -> int:
    from trailblaze.sim.scenario.loading import load_scenario, resolve_scenario, schema

    if args.schema:
        print(json.dumps(schema(), indent=2))
        return 0
    if not args.scenario:
        raise InputError("missing SCENARIO (a YAML file or a shipped name; see trailblaze run "
                         "--help)")
    path = resolve_scenario(args.scenario)
    scenario = load_scenario(path)
    changes, options = scenario_changes(args)
    scenario = apply(scenario, changes, options, path)
    out_dir = Path("runs") / scenario.name
    rrd = Path(args.rrd or scenario.recording.path or out_dir / "run.rrd")
    summary_path = Path(args.summary) if args.summary else rrd.with_name(
        "summary.json" if rrd.name == "run.rrd" else rrd.stem + ".summary.json")

    from trailblaze.sim.episode.runner import run_scenario
    from trailblaze.sim.recording.live import live_url

    live = live_url(args.spawn, args.connect)

    bar = None
    if not args.no_progress and console.interactive():
        bar = console.progress(total=scenario.limits.max_decisions, unit="dec", desc="decisions")
    try:
        result = run_scenario(
            scenario, scenario_path=path, rrd_path=rrd, summary_path=summary_path,
            on_progress=(lambda p: _update(bar, p)) if bar is not None else None, live=live,
        )
    finally:
        if bar is not None:
            bar.close()
    s = result.summary
    if args.json:
        print(json.dumps(s, indent=2))
    log.info(
        f"{s['status']}: coverage {s['coverage']:.3f}, {s['decisions']} decisions, "
        f"{s['interventions']} interventions, {s['collisions']} collisions, "
        f"{s['sim_time_s']:.1f} s sim in {s['wall_time_s']:.1f} s "
        f"(x{s['real_time_factor']:.1f}) ({s['reason']})\n"
        f"summary: {summary_path}\nrecording: {rrd}  (open: trailblaze view {rrd})"
    )
    if result.traceback:
        log.error(result.traceback.rstrip())
    return result.exit_code


def _update(bar: Any, p: Any) -> None:
    bar.n = p.decisions
    bar.set_postfix_str(
        f"cov {p.coverage:.3f} sim {p.sim_time_s:.0f}s int {p.interventions} col {p.collisions}",
        refresh=False,
    )
    bar.refresh()
