"""``trailblaze run``: one headless physics run of a scenario, with summary JSON and recording."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from trailblaze.sim.errors import InputError

HELP = "one headless physics run of a scenario file"
DESCRIPTION = """\
Run one scenario on the simulated quadruped: LiDAR scan -> occupancy map -> explorer ->
safety filter -> walk to the next cell, until the coverage target, the decision / sim-time
budget, a fall or Ctrl-C (the current move is finished, then summary and recording are
written). Writes the summary JSON and a Rerun recording (open it with `rerun FILE.rrd`).

exit codes: 0 target reached or budget spent (the summary says which), 1 the robot fell or
the run failed, 2 bad input, 130 interrupted.

scenario fields: see docs/SCENARIOS.md, or print the JSON schema with --schema.
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "run", help=HELP, description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", nargs="?", metavar="SCENARIO.yaml", help="scenario file")
    p.add_argument("--rrd", metavar="P", help="recording path (default runs/<name>/run.rrd, "
                   "or the scenario's recording.path)")
    p.add_argument("--summary", metavar="P.json",
                   help="summary path (default: next to the recording, summary.json)")
    p.add_argument("--seed", type=int, metavar="N", help="override the scenario's seed")
    p.add_argument("--explorer", metavar="E",
                   help="sga | sga-paper | frontier | random | a checkpoint path")
    p.add_argument("--locomotion", choices=("legged", "planar"), help="override locomotion")
    p.add_argument("--greedy", action="store_true", help="learned policies act greedily")
    p.add_argument("--max-decisions", type=int, metavar="N", help="override the decision budget")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--schema", action="store_true",
                   help="print the scenario JSON schema (every field, documented) and exit")
    return p


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if args.seed is not None:
        out["seed"] = args.seed
    if args.explorer is not None:
        e = args.explorer
        if e.endswith(".pt") or "/" in e:
            out["explorer.name"] = "sga"  # the loader reads the network kind from the file
            out["explorer.checkpoint"] = str(Path(e).resolve())
        else:
            out["explorer.name"] = e
            out["explorer.checkpoint"] = None
    if args.locomotion is not None:
        out["locomotion"] = args.locomotion
    if args.greedy:
        out["explorer.greedy"] = True
    if args.max_decisions is not None:
        out["limits.max_decisions"] = args.max_decisions
    return out


_OPTION = {"seed": "--seed", "explorer": "--explorer", "locomotion": "--locomotion",
           "limits.max_decisions": "--max-decisions"}


def run(args: argparse.Namespace) -> int:
    from trailblaze.sim.run.scenario import load_scenario, override, schema

    if args.schema:
        print(json.dumps(schema(), indent=2))
        return 0
    if not args.scenario:
        raise InputError("missing SCENARIO.yaml (see trailblaze run --help)")
    scenario = load_scenario(args.scenario)
    changes = _overrides(args)
    if changes:
        try:
            scenario = override(scenario, changes, file="command line")
        except InputError as err:
            field = err.field or ""
            opt = next((o for k, o in _OPTION.items() if field.startswith(k)), field)
            raise InputError(str(err).split(": ", 2)[-1], field=opt) from None
    out_dir = Path("runs") / scenario.name
    rrd = Path(args.rrd or scenario.recording.path or out_dir / "run.rrd")
    summary_path = Path(args.summary) if args.summary else rrd.with_name(
        "summary.json" if rrd.name == "run.rrd" else rrd.stem + ".summary.json")

    from trailblaze.sim.run.runner import run_scenario

    bar = None if args.no_progress else _bar(scenario.limits.max_decisions)
    try:
        result = run_scenario(
            scenario, scenario_path=args.scenario, rrd_path=rrd, summary_path=summary_path,
            on_progress=(lambda p: _update(bar, p)) if bar is not None else None,
        )
    finally:
        if bar is not None:
            bar.close()
    s = result.summary
    sys.stderr.write(
        f"{s['status']}: coverage {s['coverage']:.3f}, {s['decisions']} decisions, "
        f"{s['interventions']} interventions, {s['collisions']} collisions, "
        f"{s['sim_time_s']:.1f} s sim in {s['wall_time_s']:.1f} s "
        f"(x{s['real_time_factor']:.1f}) ({s['reason']})\n"
        f"summary: {summary_path}\nrecording: {rrd}  (open: rerun {rrd})\n"
    )
    if result.traceback:
        sys.stderr.write(result.traceback)
    return result.exit_code


def _bar(total: int) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, unit="dec", desc="decisions", dynamic_ncols=True, file=sys.stderr)


def _update(bar: Any, p: Any) -> None:
    bar.n = p.decisions
    bar.set_postfix_str(
        f"cov {p.coverage:.3f} sim {p.sim_time_s:.0f}s int {p.interventions} col {p.collisions}",
        refresh=False,
    )
    bar.refresh()
