"""The margin to failure (``trailblaze margin``): the largest value of one scenario field at
which the gate's criteria still hold, found by bisection over whole runs.

A level is one value of the field: the scenario (with its suite entry's overrides, when the
suite runs it) at every seed, judged by that entry's criteria (``validate.judge``, the gate's
own code). The search first runs ``lo`` and ``hi``; when ``lo`` passes and ``hi`` fails it
halves the interval between the last passing and the first failing value until it is no
wider than the tolerance. It assumes the criteria fail from some value on and keep failing
beyond it (a margin, not a map); ``lo`` > ``hi`` searches downwards (friction). A level stops
at its first seed that breaks a per-run criterion (the level fails whatever the others do).

A field whose value is a [min, max] range (``randomize.friction``) is set to [v, v] at each
level. Results: ``DIR/margin.json`` (``MARGIN_KEYS``), ``DIR/margin.png``, the runs'
summaries under ``DIR/levels/<value>/<seed>.json`` (reused by the same command again).
``margins_markdown`` / ``margins_html`` show the margins stored under a validate report's
folder (``DIR/margins/*/margin.json``).
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.episode.status import FINISHED
from trailblaze.sim.errors import InputError
from trailblaze.sim.gate.suite import Criteria, Entry
from trailblaze.sim.gate.validate import RunRecord, judge
from trailblaze.sim.scenario.loading import load_scenario, override

MARGIN_KEYS = ("key", "lo", "hi", "passes_up_to", "fails_at", "levels")
"""The keys ``margin.json`` always has (docs/DESIGN.md); more follow them."""
REFERENCES: dict[str, str] = {
    "robot.actuation.latency_s": "a Go1's actuation lag is ~0.02-0.03 s",
    "randomize.push.velocity_mps": "legged_gym pushes up to 1.0 m/s",
    "randomize.friction": "mujoco_playground's floor friction is [0.4, 1.0]",
}
"""What the real robot or the published training ranges show, beside a margin."""
_EARLY_STOP_EXEMPT = {"min_median_coverage"}


@dataclass(frozen=True)
class MarginTask:
    """What to search: the scenario (file), the field, the interval, seeds, criteria."""

    scenario_path: Path
    key: str
    lo: float
    hi: float
    seeds: range
    overrides: dict[str, Any]
    """The suite entry's overrides (locomotion, decisions...) and the explorer's fields."""
    criteria: Criteria
    label: str
    tolerance: float


def parse_vary(text: str) -> tuple[str, float, float]:
    """``KEY=LO:HI`` -> (key, lo, hi); InputError naming ``--vary`` otherwise."""
    key, sep, rng = text.partition("=")
    a, sep2, b = rng.partition(":")
    try:
        if not (sep and sep2 and key):
            raise ValueError
        lo, hi = float(a), float(b)
    except ValueError:
        raise InputError(f"must be KEY=LO:HI (numbers), got {text!r}", field="--vary") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo == hi:
        raise InputError(f"need finite LO != HI, got {text!r}", field="--vary")
    return key, lo, hi


def _get(data: dict[str, Any], key: str) -> Any:
    for part in key.split("."):
        if not isinstance(data, dict) or part not in data:
            return None
        data = data[part]
    return data


def level_value(task: MarginTask, value: float) -> Any:
    """The field's value at ``value``: a number, or [v, v] for a [min, max] field."""
    base = override(load_scenario(task.scenario_path), task.overrides, file="margin")
    now = _get(base.model_dump(mode="json"), task.key)
    if isinstance(now, list) and len(now) == 2:
        return [value, value]
    try:  # a range field left unset takes [v, v] too
        override(base, {task.key: value}, file="margin")
    except InputError:
        try:
            override(base, {task.key: [value, value]}, file="margin")
        except InputError:
            return value  # neither: the scalar's error is the one to show
        return [value, value]
    return value


def check_task(task: MarginTask) -> None:
    """Both ends must make a valid scenario (InputError naming ``--vary`` otherwise)."""
    for v in (task.lo, task.hi):
        try:
            override(load_scenario(task.scenario_path),
                     {**task.overrides, task.key: level_value(task, v)}, file="margin")
        except InputError as err:
            raise InputError(f"{task.key}={v:g}: {str(err).split(': ', 2)[-1]}",
                             field="--vary") from None


def _record(label: str, seed: int, s: dict[str, Any], file: str) -> RunRecord:
    return RunRecord(label=label, seed=seed, scenario=str(s.get("scenario")),
                     locomotion=s.get("locomotion"), status=str(s.get("status")),
                     coverage=s.get("coverage"), decisions=s.get("decisions"),
                     collisions=s.get("collisions"), interventions=s.get("interventions"),
                     move_timeouts=s.get("move_timeouts"),
                     coverage_at_decision=list(s.get("coverage_at_decision") or []),
                     summary_file=file, rrd_file=None, summary=s)


def _fmt(v: float) -> str:
    return f"{v:.6g}"


def run_level(task: MarginTask, value: float, out: Path,
              log: Callable[[str], None] = lambda _m: None) -> dict[str, Any]:
    """One level: the seeds in order (a stored summary of the same setting is reused), until
    one breaks a per-run criterion; {value, passed, failures, runs}."""
    set_to = level_value(task, value)
    folder = out / "levels" / _fmt(value)
    folder.mkdir(parents=True, exist_ok=True)
    entry = Entry(0, task.label, task.scenario_path, task.seeds, task.overrides, task.criteria)
    records: list[RunRecord] = []
    failures: list[Any] = []
    ident = {"overrides": {**task.overrides, task.key: set_to}}
    for seed in task.seeds:
        path = folder / f"{seed}.json"
        summary = None
        if path.is_file():
            old = json.loads(path.read_text(encoding="utf-8"))
            if old.get("margin") == {**ident, "seed": seed} and old.get("status") in FINISHED:
                summary = old
        if summary is None:
            s = override(load_scenario(task.scenario_path),
                         {**task.overrides, task.key: set_to, "seed": seed}, file="margin")
            summary = dict(run_scenario(s, scenario_path=task.scenario_path,
                                        handle_signals=False).summary)
            summary["margin"] = {**ident, "seed": seed}
            path.write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
        records.append(_record(task.label, seed, summary, path.relative_to(out).as_posix()))
        failures = judge([entry], records)
        log(f"  {task.key}={_fmt(value)} seed {seed}: {summary['status']}, coverage "
            f"{summary['coverage']:.3f}, {summary['collisions']} collisions")
        if any(f.criterion not in _EARLY_STOP_EXEMPT for f in failures):
            break
    bad = {s for f in failures for s in f.seeds}
    runs = [{"seed": r.seed, "status": r.status, "coverage": r.coverage,
             "collisions": r.collisions, "move_timeouts": r.move_timeouts,
             "fall_cause": (r.summary.get("fall") or {}).get("cause"),
             "passed": r.seed not in bad, "summary_file": r.summary_file} for r in records]
    return {"value": value, "set": set_to, "passed": not failures,
            "failures": [{"criterion": f.criterion, "seeds": list(f.seeds), "detail": f.detail}
                         for f in failures], "runs": runs}


def find_margin(task: MarginTask, out: Path,
                log: Callable[[str], None] = lambda _m: None) -> dict[str, Any]:
    """Bisect ``task``; the margin.json document (without the provenance the command adds)."""
    out.mkdir(parents=True, exist_ok=True)
    levels: list[dict[str, Any]] = []

    def level(v: float) -> bool:
        lv = run_level(task, v, out, log)
        levels.append(lv)
        log(f"{task.key}={_fmt(v)}: {'pass' if lv['passed'] else 'FAIL'}")
        return bool(lv["passed"])

    good: float | None = None
    bad: float | None = None
    if not level(task.lo):
        bad = task.lo
    elif level(task.hi):
        good = task.hi
    else:
        good, bad = task.lo, task.hi
        while abs(bad - good) > task.tolerance * (1 + 1e-9):
            mid = round(0.5 * (good + bad), 9)
            if level(mid):
                good = mid
            else:
                bad = mid
    doc = {"key": task.key, "lo": task.lo, "hi": task.hi, "passes_up_to": good,
           "fails_at": bad, "levels": levels, "tolerance": task.tolerance,
           "seeds": f"{task.seeds.start}:{task.seeds.stop}", "entry": task.label,
           "scenario": str(task.scenario_path), "overrides": task.overrides,
           "criteria": task.criteria.model_dump(exclude_none=True),
           "reference": REFERENCES.get(task.key)}
    return doc


def plot_margin(doc: dict[str, Any], path: Path) -> None:
    """Every run of every level (pass o, fail x) against the value; the margin marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    for lv in doc["levels"]:
        for r in lv["runs"]:
            ok = r["passed"]
            ax.scatter([lv["value"]], [r["seed"]], marker="o" if ok else "x", s=36,
                       color="#2e7d32" if ok else "#c62828", zorder=3)
    if doc["passes_up_to"] is not None:
        ax.axvline(doc["passes_up_to"], color="#2e7d32", ls="--",
                   label=f"passes {'down' if doc['lo'] > doc['hi'] else 'up'} to "
                         f"{_fmt(doc['passes_up_to'])}")
    if doc["fails_at"] is not None:
        ax.axvline(doc["fails_at"], color="#c62828", ls=":",
                   label=f"fails at {_fmt(doc['fails_at'])}")
    seeds = sorted({r["seed"] for lv in doc["levels"] for r in lv["runs"]})
    ax.set_yticks(seeds)  # whole seeds, not a continuous axis
    ax.set_xlabel(doc["key"])
    ax.set_ylabel("seed")
    ax.set_title(f"margin to failure: {doc['entry']} (o pass, x fail)", fontsize=10)
    if doc["passes_up_to"] is not None or doc["fails_at"] is not None:
        ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def sentence(doc: dict[str, Any]) -> str:
    """One line: 'passes up to V of KEY (fails at W); reference'."""
    key, good, bad = doc["key"], doc["passes_up_to"], doc["fails_at"]
    if good is None:
        text = f"fails already at {_fmt(bad)} of `{key}`"
    elif bad is None:
        text = f"passes up to {_fmt(good)} of `{key}` (the whole interval searched)"
    else:
        text = f"passes up to {_fmt(good)} of `{key}`, fails at {_fmt(bad)}"
    ref = doc.get("reference")
    return f"{doc.get('entry', '')}: {text}" + (f"; {ref}" if ref else "")


def stored_margins(report_dir: Path) -> list[dict[str, Any]]:
    """The margin.json documents under ``report_dir/margins/*/`` (unreadable ones skipped)."""
    out = []
    for p in sorted((report_dir / "margins").glob("*/margin.json")):
        try:
            doc = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(doc, dict) and all(k in doc for k in MARGIN_KEYS):
            out.append(doc)
    return out


def margins_markdown(report_dir: Path) -> str:
    """The report's "Margins to failure" section ("" when none is stored)."""
    docs = stored_margins(report_dir)
    if not docs:
        return ""
    lines = ["## Margins to failure", "",
             "`trailblaze margin` results stored under `margins/` (the gate's criteria, "
             "bisection over whole runs):", ""]
    lines += [f"- {sentence(d)} (seeds {d.get('seeds')})" for d in docs]
    return "\n".join(lines) + "\n"


def margins_html(report_dir: Path) -> str:
    """The same section as HTML ("" when none is stored)."""
    docs = stored_margins(report_dir)
    if not docs:
        return ""
    items = "".join(f"<li>{html.escape(sentence(d))} (seeds {html.escape(str(d.get('seeds')))})"
                    "</li>" for d in docs)
    return ("<h2>Margins to failure</h2><p class=\"muted\">trailblaze margin results stored "
            f"under margins/ (the gate's criteria, bisection over whole runs)</p><ul>{items}</ul>")
