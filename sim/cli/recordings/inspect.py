"""``trailblaze inspect``: what a run did, read back from its recording alone (no re-run): the
summary, its events, its data as tables, a figure; several recordings side by side."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from trailblaze.sim.errors import InputError

HELP = "a run's summary, events, tables and figure from its recording (.rrd); compare runs"
EXAMPLES = """\
examples:
  trailblaze inspect runs/quick/run.rrd                 the summary as a table
  trailblaze inspect runs/quick/run.rrd --json          the summary JSON, as the run wrote it
  trailblaze inspect runs/quick/run.rrd --events        collisions, timeouts, falls: when, what
  trailblaze inspect runs/quick/run.rrd --export out/   decisions/trajectory/events .csv+.parquet
  trailblaze inspect runs/quick/run.rrd --plot run.png  path over the final map, coverage curve
  trailblaze inspect a.rrd b.rrd --plot cov.png         side by side; coverage curves overlaid
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "inspect", help=HELP,
        description="Read a run back from its Rerun recording alone: the summary (the same "
        "figures as the run's summary JSON), the events (--events), the per-decision, "
        "trajectory and events tables (--export), a figure (--plot). With several recordings: "
        "the summaries side by side, the best value of each figure marked. docs/INSPECT.md.",
        epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("rrd", metavar="RUN.rrd", nargs="+", help="recording(s) written by "
                   "trailblaze run")
    p.add_argument("--json", action="store_true", help="print the summary JSON (a list with "
                   "several recordings)")
    p.add_argument("--events", action="store_true", help="list what went wrong and when")
    p.add_argument("--export", metavar="DIR", help="write decisions.csv, trajectory.csv, "
                   "events.csv (and .parquet), summary.json into DIR (DIR/<name>/ for several)")
    p.add_argument("--plot", metavar="PNG", help="write the run's figure (several: their "
                   "coverage curves on one axis)")
    return p


def _load(path: str) -> Any:
    from trailblaze.sim.inspect.plots import PLOT_ENTITIES
    from trailblaze.sim.inspect.tables import ENTITIES
    from trailblaze.sim.recording.reader import read_recording

    try:
        rec = read_recording(path, tuple(dict.fromkeys((*ENTITIES, *PLOT_ENTITIES))))
    except FileNotFoundError:
        raise InputError("no such file", file=path) from None
    except ValueError as err:
        raise InputError(str(err).splitlines()[0], file=path) from None
    return rec


def _recovered(path: str, rec: Any) -> InputError:
    """The one line for a truncated recording: what was read from it."""
    from trailblaze.sim.inspect.tables import decision_table, trajectory_table
    from trailblaze.sim.recording.events import event_table

    n_d, n_t = len(decision_table(rec)["decision"]), len(trajectory_table(rec)["x"])
    n_e = len(event_table(rec)[0]["kind"])
    return InputError(f"{rec.truncated}; recovered {n_d} decisions, {n_t} trunk poses, {n_e} "
                      f"events, {'the summary' if rec.summary else 'no summary'} (--export, "
                      "--events and --plot write what it holds)", file=path)


def run(args: argparse.Namespace) -> int:
    from trailblaze.sim.inspect.tables import export
    from trailblaze.sim.recording.events import event_table, format_events

    paths: list[str] = list(args.rrd)
    recs = [_load(p) for p in paths]
    labels = _labels(paths)
    if args.export:
        for label, rec in zip(labels, recs, strict=True):
            out = Path(args.export) / label if len(recs) > 1 else Path(args.export)
            done = export(rec, out)
            rows = ", ".join(f"{k} {v}" for k, v in done["rows"].items())
            print(f"{out}: {', '.join(done['files'])} (rows: {rows})")
            for n in done["notes"]:
                print(f"  note: {n}")
    if args.plot:
        _plot(recs, labels, args.plot)
        print(f"figure: {args.plot}")
    if args.events:
        for label, rec in zip(labels, recs, strict=True):
            ev, source = event_table(rec)
            if len(recs) > 1:
                print(f"== {label}")
            print(format_events(ev))
            if source != "recording":
                print(f"(from the {source})")
    cut = [(p, r) for p, r in zip(paths, recs, strict=True) if r.truncated]
    if cut:  # after writing what could be read
        raise _recovered(*cut[0])
    if args.export or args.events or (args.plot and len(recs) == 1):
        return 0
    missing = [p for p, r in zip(paths, recs, strict=True) if r.summary is None]
    if missing:
        raise InputError("the recording holds no summary (did the run end?); --events, "
                         "--export and --plot read what it holds", file=missing[0])
    summaries = [r.summary for r in recs]
    if args.json:
        print(json.dumps(summaries[0] if len(recs) == 1 else summaries, indent=2))
    elif len(recs) == 1:
        print(table(summaries[0]))
    else:
        from trailblaze.sim.inspect.compare import compare_table

        print(compare_table(labels, summaries))
    return 0


def _plot(recs: list[Any], labels: list[str], out: str) -> None:
    from trailblaze.sim.inspect.plots import plot_coverage, plot_run
    from trailblaze.sim.inspect.tables import decision_table, trajectory_table
    from trailblaze.sim.recording.events import event_table

    if not str(out).lower().endswith(".png"):
        raise InputError("the figure is written as PNG: name a .png file", field="--plot")
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    if len(recs) == 1:
        rec = recs[0]
        plot_run(rec, decision_table(rec), trajectory_table(rec), event_table(rec)[0], out)
        return
    runs = []
    for label, rec in zip(labels, recs, strict=True):
        s = rec.summary or {}
        runs.append((f"{label}: {s.get('explorer', '?')} {s.get('locomotion', '')}, "
                     f"{s.get('scenario', '?')} seed {s.get('seed', '?')}", decision_table(rec)))
    plot_coverage(runs, out)


def _labels(paths: list[str]) -> list[str]:
    """Short unique names of the recordings: file stems, or parent/stem where stems clash."""
    stems = [Path(p).stem for p in paths]
    if len(set(stems)) == len(stems):
        return stems
    out = [f"{Path(p).parent.name}_{Path(p).stem}" for p in paths]
    return out if len(set(out)) == len(out) else [f"{k}_{s}" for k, s in enumerate(stems)]


def table(summary: dict[str, Any]) -> str:
    """Two aligned columns, one row per figure; lists and nested objects shortened."""
    rows = []
    for k, v in summary.items():
        if k == "scenario_effective":
            v = "the scenario as run (see --json)"
        elif k == "coverage_at_decision":
            tail = ", ".join(f"{x:.3f}" for x in v[-5:])
            v = f"{len(v)} values, last: {tail}" if v else "none"
        elif k == "collision_events":
            v = f"{len(v)} listed (--events: every event, with its decision)"
        elif k == "fall" and isinstance(v, dict):
            v = f"at {v['time_s']:.2f} s, cause {v['cause']}: {v['detail']} (--json: evidence)"
        elif k == "stuck" and isinstance(v, dict):
            x, y = v["position_m"]
            v = (f"cell {v['cell']} at ({x:.2f}, {y:.2f}) m, declared at decision "
                 f"{v['decision']}")
        elif isinstance(v, float):
            v = f"{v:.6g}"
        elif isinstance(v, dict):
            v = ", ".join(f"{a}={b}" for a, b in v.items())
        rows.append((k, str(v)))
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)
