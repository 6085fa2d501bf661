"""The pre-hardware gate: a suite's runs on the sweep machinery, judged against its criteria.

``validate`` plans every suite entry x seed as one sweep (``sim/batch/sweep.py``; resumable,
one progress bar, Ctrl-C leaves what finished), reads each run's summary back, checks the
criteria (``Failure`` rows: which criterion, which entry, which seeds) and gathers the data
the report shows (``Report``; rendered by ``trailblaze.sim.gate.report``). Docs:
docs/VALIDATE.md.
"""

from __future__ import annotations

import datetime as dt
import json
import platform
import shlex
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from trailblaze.policy.evaluation.stats import quartiles
from trailblaze.sim.batch.plan import plan
from trailblaze.sim.batch.results import result_path
from trailblaze.sim.batch.sweep import RunSpec, run_sweep
from trailblaze.sim.episode.build import explorer_file
from trailblaze.sim.episode.status import FINISHED
from trailblaze.sim.gate.suite import Criteria, Entry, Suite
from trailblaze.sim.scenario.provenance import sha256_file, versions


@dataclass
class RunRecord:
    """One run's figures as the report shows them (metrics None when the run errored)."""

    label: str
    seed: int
    scenario: str
    locomotion: str | None
    status: str
    coverage: float | None
    decisions: int | None
    collisions: int | None
    interventions: int | None
    move_timeouts: int | None
    coverage_at_decision: list[float]
    summary_file: str
    """The run's summary JSON, relative to the report's folder."""
    rrd_file: str | None
    """Its recording, relative to the report's folder (None when none was written)."""
    error: str = ""
    summary: dict[str, Any] = field(default_factory=dict, repr=False)
    reproduce: str = ""
    """The one-line ``trailblaze run`` command that runs it again."""

    @property
    def end_reason(self) -> str:
        return str(self.summary.get("end_reason") or self.summary.get("reason") or self.error)

    @property
    def min_clearance_m(self) -> float | None:
        return self.summary.get("min_clearance_m")

    @property
    def traceback(self) -> str:
        return str(self.summary.get("traceback") or "")

    @property
    def fell(self) -> bool:
        return self.status == "fell"

    @property
    def interventions_rate(self) -> float | None:
        if self.interventions is None or not self.decisions:
            return None
        return self.interventions / self.decisions


@dataclass(frozen=True)
class Failure:
    """A criterion not met by an entry: the seeds at fault (all of them for a median)."""

    criterion: str
    label: str
    seeds: tuple[int, ...]
    detail: str


@dataclass
class Report:
    """Everything ``report.md`` / ``report.html`` show."""

    suite: Suite
    explorer: str
    records: list[RunRecord]
    failures: list[Failure]
    provenance: dict[str, Any]
    not_run: int = 0
    interrupted: bool = False
    wall_time_s: float = 0.0
    reused: int = 0
    """Runs whose stored results in the output folder were reused (a resumed gate)."""
    stale: dict[str, int] = field(default_factory=dict)
    """Stored runs not reused, by what differed from this call (``explorer_sha256``...)."""
    fresh: bool = False
    """``--fresh``: nothing stored was reused."""

    def failing(self) -> list[RunRecord]:
        """The runs at fault: failing a criterion, stuck or errored, in suite order."""
        bad = {(f.label, s) for f in self.failures for s in f.seeds}
        return [r for r in self.records if (r.label, r.seed) in bad]

    def min_clearance(self) -> RunRecord | None:
        """The run that came closest to an obstacle (None when no run came within 2 m)."""
        near = [r for r in self.records if r.min_clearance_m is not None]
        return min(near, key=lambda r: r.min_clearance_m) if near else None

    @property
    def verdict(self) -> str:
        """PASS, FAIL, or INCOMPLETE (interrupted, or runs missing: nothing can be claimed)."""
        if self.failures:
            return "FAIL"
        return "INCOMPLETE" if self.interrupted or self.not_run else "PASS"

    @property
    def exit_code(self) -> int:
        """130 interrupted, 0 PASS, else 1."""
        return 130 if self.interrupted else 0 if self.verdict == "PASS" else 1

    def of(self, label: str) -> list[RunRecord]:
        return [r for r in self.records if r.label == label]

    def worst(self) -> RunRecord | None:
        """The run to picture: failing a criterion first, then fell, most collisions, least
        coverage; only runs with a recording."""
        bad = {(f.label, s) for f in self.failures for s in f.seeds}
        shown = [r for r in self.records if r.rrd_file and r.status != "error"]
        if not shown:
            return None
        return max(shown, key=lambda r: ((r.label, r.seed) in bad, r.fell, r.collisions or 0,
                                         -(r.coverage or 0.0), -r.seed))


def specs_of(suite: Suite, out_dir: Path) -> list[RunSpec]:
    """Every entry x seed as a sweep spec, filed under the entry's label, recorded."""
    specs: list[RunSpec] = []
    out = out_dir.resolve()
    for e in suite.entries:
        for sp in plan([e.scenario_path], e.seeds, e.overrides, out_dir):
            specs.append(replace(sp, name=e.label, rrd_path=str(
                out / "recordings" / e.label / f"{sp.seed}.rrd")))
    return specs


def validate(suite: Suite, explorer: str, out_dir: str | Path, *, command: str,
             backend: str = "process", workers: int | None = None, progress: bool = True,
             handle_signals: bool = True, fresh: bool = False,
             lines: Callable[[str], None] | None = None) -> Report:
    """Run the suite and judge it. A run stored in ``out_dir`` is reused only when
    everything that decides it is identical (``RunSpec.identity``: the scenario's sha256
    and overrides, seed, locomotion, the explorer and its file's sha256, the package
    version); ``fresh`` reuses nothing. ``lines``: called with one line per finished run."""
    out = Path(out_dir)
    specs = specs_of(suite, out)
    stale = {} if fresh else stale_runs(out, specs)

    def on_run(spec: RunSpec, s: dict[str, Any], done: int, total: int) -> None:
        if lines is not None:
            lines(run_line(spec, s, done, total))

    outcome = run_sweep(specs, out, backend=backend, workers=workers, progress=progress,
                        handle_signals=handle_signals, fresh=fresh, on_run=on_run)
    entries = {e.label: e for e in suite.entries}
    records = [r for r in (_record(out, s, entries[s.name], explorer) for s in specs)
               if r is not None]
    failures = judge(suite.entries, records)
    prov = provenance(suite, explorer, records, command, backend, outcome.summary["workers"])
    return Report(suite, explorer, records, failures, prov, not_run=len(specs) - len(records),
                  interrupted=outcome.interrupted, wall_time_s=outcome.wall_time_s,
                  reused=outcome.skipped, stale=stale, fresh=fresh)


def run_line(spec: RunSpec, s: dict[str, Any], done: int, total: int) -> str:
    """One finished run as a log line: entry, seed, status, coverage, collisions, seconds."""
    cov = s.get("coverage")
    shown = f"{cov:.3f}" if isinstance(cov, float | int) else "-"
    wall = s.get("wall_time_s")
    secs = f"{wall:.1f} s" if isinstance(wall, float | int) else "- s"
    return (f"validate: [{done}/{total}] {spec.name} seed {spec.seed}: {s.get('status')}, "
            f"coverage {shown}, {s.get('collisions', '-')} collisions, {secs}")


def stale_runs(out: Path, specs: list[RunSpec]) -> dict[str, int]:
    """Stored runs in ``out`` for these specs that will not be reused, counted by the parts
    of their identity that differ (``explorer_sha256``, ``trailblaze``...)."""
    counts: dict[str, int] = {}
    for spec in specs:
        try:
            stored = json.loads(result_path(out, spec.name, spec.seed).read_text(
                encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if not isinstance(stored, dict) or stored.get("status") == "interrupted":
            continue
        old, new = stored.get("sweep") or {}, spec.identity()
        if not isinstance(old, dict):
            old = {}
        diff = [k for k in new if old.get(k) != new[k]]
        if not diff and stored.get("explorer_sha256", spec.explorer_sha256) != (
                spec.explorer_sha256):
            diff = ["explorer_sha256"]
        if diff:
            key = " and ".join(diff)
            counts[key] = counts.get(key, 0) + 1
    return counts


def reproduce(entry: Entry, seed: int, explorer: str) -> str:
    """The ``trailblaze run`` line that runs one suite run again (a shipped scenario by its
    name, the entry's overrides as options, the explorer as validated)."""
    from trailblaze.resources import shipped_scenarios

    shipped = {v.resolve(): k for k, v in shipped_scenarios().items()}
    scen = shipped.get(entry.scenario_path.resolve(), str(entry.scenario_path))
    ov = dict(entry.overrides)
    name, ckpt = ov.pop("explorer.name", None), ov.pop("explorer.checkpoint", None)
    ov.pop("explorer.greedy", None)
    ex = ckpt or (name if name is not None else explorer)
    args = ["trailblaze", "run", scen, "--seed", str(seed), "--explorer", str(ex)]
    if "locomotion" in ov:
        args += ["--locomotion", str(ov.pop("locomotion"))]
    if "limits.max_decisions" in ov:
        args += ["--max-decisions", str(ov.pop("limits.max_decisions"))]
    for k, v in ov.items():
        args += ["--set", f"{k}={v if isinstance(v, str) else json.dumps(v)}"]
    return shlex.join(args)


def _record(out: Path, spec: RunSpec, entry: Entry, explorer: str) -> RunRecord | None:
    path = result_path(out, spec.name, spec.seed)
    try:
        s = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if s.get("sweep") != spec.identity() or s.get("status") == "interrupted":
        return None  # left over from another suite, or not finished: not this suite's result
    rrd = Path(spec.rrd_path) if spec.rrd_path else None
    return RunRecord(
        label=spec.name, seed=spec.seed, scenario=str(s.get("scenario")),
        locomotion=s.get("locomotion"), status=str(s.get("status")),
        coverage=s.get("coverage"), decisions=s.get("decisions"),
        collisions=s.get("collisions"), interventions=s.get("interventions"),
        move_timeouts=s.get("move_timeouts"),
        coverage_at_decision=list(s.get("coverage_at_decision") or []),
        summary_file=path.relative_to(out).as_posix(),
        rrd_file=(rrd.relative_to(out.resolve()).as_posix()
                  if rrd is not None and rrd.is_file() else None),
        error=str(s.get("error") or ""), summary=s,
        reproduce=reproduce(entry, spec.seed, explorer))


def judge(entries: tuple[Entry, ...] | list[Entry], records: list[RunRecord]) -> list[Failure]:
    """The criteria not met, entry by entry (each with its effective criteria)."""
    out: list[Failure] = []
    for e in entries:
        out.extend(_judge_entry(e.label, e.criteria, [r for r in records if r.label == e.label]))
    return out


def _judge_entry(label: str, c: Criteria, runs: list[RunRecord]) -> list[Failure]:
    done = [r for r in runs if r.status in FINISHED]
    out: list[Failure] = []

    def per_run(name: str, limit: float | None, value: Any, worse: Any, what: str,
                fmt: str = "{:g}") -> None:
        if limit is None:
            return
        bad = [r for r in done if value(r) is not None and worse(value(r), limit)]
        if bad:
            shown = ", ".join(f"seed {r.seed}: {fmt.format(value(r))}" for r in bad)
            out.append(Failure(name, label, tuple(r.seed for r in bad),
                               f"{what} {'<' if worse(0, 1) else '>'} {limit:g} ({shown})"))

    def lt(a: float, b: float) -> bool:
        return a < b

    def gt(a: float, b: float) -> bool:
        return a > b

    per_run("max_collisions_per_run", c.max_collisions_per_run, lambda r: r.collisions, gt,
            "collisions")
    per_run("min_coverage", c.min_coverage, lambda r: r.coverage, lt, "coverage", "{:.3f}")
    per_run("max_interventions_rate", c.max_interventions_rate, lambda r: r.interventions_rate,
            gt, "interventions per decision", "{:.3f}")
    per_run("max_move_timeouts_per_run", c.max_move_timeouts_per_run,
            lambda r: r.move_timeouts, gt, "move timeouts")
    stuck = [r for r in runs if r.status == "stuck"]
    if c.max_stuck_runs is not None and len(stuck) > c.max_stuck_runs:
        first = stuck[0].end_reason[:200]
        out.append(Failure("max_stuck_runs", label, tuple(r.seed for r in stuck),
                           f"{len(stuck)} of {len(runs)} runs stuck > {c.max_stuck_runs} "
                           f"allowed (seed {stuck[0].seed}: {first})"))
    falls = [r for r in runs if r.fell]
    if c.max_falls is not None and len(falls) > c.max_falls:
        out.append(Failure("max_falls", label, tuple(r.seed for r in falls),
                           f"{len(falls)} of {len(runs)} runs fell > {c.max_falls} allowed"))
    errors = [r for r in runs if r.status == "error"]
    if len(errors) > c.max_error_runs:
        first = errors[0].error[:160]
        out.append(Failure("max_error_runs", label, tuple(r.seed for r in errors),
                           f"{len(errors)} runs failed to run > {c.max_error_runs} allowed "
                           f"(seed {errors[0].seed}: {first})"))
    if c.min_median_coverage is not None and done:
        med = quartiles(r.coverage for r in done if r.coverage is not None)["median"]
        if med is None or med < c.min_median_coverage:
            out.append(Failure("min_median_coverage", label, tuple(r.seed for r in done),
                               f"median coverage {med if med is None else round(med, 3)} < "
                               f"{c.min_median_coverage:g}"))
    return out


def provenance(suite: Suite, explorer: str, records: list[RunRecord], command: str,
               backend: str, workers: int) -> dict[str, Any]:
    """What makes the result citable: explorer and file digests, versions, date, command."""
    ex: dict[str, Any] = {"name": explorer}
    fields = suite.entries[0].overrides if suite.entries else {}
    path, sha = explorer_file(str(fields.get("explorer.name") or explorer),
                              fields.get("explorer.checkpoint"))
    if sha is not None:
        ex.update(path=str(path), sha256=sha)
    ex["runs_sha256"] = sorted({str(r.summary.get("explorer_sha256")) for r in records
                                if r.summary.get("explorer_sha256")})
    scenarios = {str(e.scenario_path): sha256_file(e.scenario_path) for e in suite.entries}
    now = versions()
    return {
        "runs_versions_match": all(r.summary.get("versions", now) == now for r in records),
        "explorer": ex,
        "suite": {"name": suite.model.name, "path": str(suite.path), "sha256": suite.sha256},
        "scenarios": scenarios,
        "versions": now,
        "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
        "command": command,
        "host": f"{platform.node()} ({platform.machine()}, {platform.system()})",
        "backend": f"{backend}, {workers} workers",
    }


def curve_band(records: list[RunRecord]) -> tuple[list[int], list[float], list[float],
                                                  list[float]]:
    """(decisions, median, q1, q3) of coverage per decision over the seeds; a run that ended
    early keeps its final coverage (it is done, not at zero)."""
    curves = [r.coverage_at_decision for r in records if r.coverage_at_decision]
    n = max((len(c) for c in curves), default=0)
    xs, med, lo, hi = [], [], [], []
    for k in range(n):
        q = quartiles(c[min(k, len(c) - 1)] for c in curves)
        xs.append(k + 1)
        med.append(q["median"] or 0.0)
        lo.append(q["q1"] or 0.0)
        hi.append(q["q3"] or 0.0)
    return xs, med, lo, hi
