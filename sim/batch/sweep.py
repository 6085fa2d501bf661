"""Sweeps: every scenario x seed as an independent physics run, on local processes or on Ray.

The parts live by concept: the plan (``sim/batch/plan.py``), where runs execute
(``sim/batch/backends.py``), the results on disk (``sim/batch/results.py``); this module runs
a plan and re-exports their public names.

Layout of a sweep folder ``DIR`` (docs/RELIABILITY.md):

* ``DIR/runs/<scenario>/<seed>.json``: the run's summary (docs/DESIGN.md keys) plus ``error`` and
  ``sweep`` (what identifies the run: scenario sha256, seed, overrides). Written by the
  parent only, atomically (temp file + ``os.replace``), so a file that exists is whole.
* ``DIR/recordings/<scenario>/<seed>.rrd`` with ``recordings=True``.
* ``DIR/results.csv``: one row per run (``RESULT_COLUMNS``), appended as runs finish and
  rewritten sorted at the end; ``DIR/summary.json``: medians and IQRs per scenario.

A run whose JSON exists with the same ``sweep`` identity and a status other than
``interrupted`` is skipped (``error`` too, unless ``retry_errors``). One failing run is
recorded (status ``error`` and the message) and never stops the others. The first SIGINT /
SIGTERM asks every run in flight to stop after its current move (each writes status
``interrupted`` and a readable recording); runs not started are left for a resumed sweep.
A second signal stops at once (runs in flight are killed).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from trailblaze import console
from trailblaze.sim.batch.backends import default_workers, execute, process_backend, ray_backend
from trailblaze.sim.batch.plan import RunSpec, field_overrides, parse_seeds, plan
from trailblaze.sim.batch.results import (
    METRICS,
    RESULT_COLUMNS,
    ResultsTable,
    load_result,
    pending,
    result_path,
    row_of,
    summarize,
    write_json_atomic,
)
from trailblaze.sim.episode.interrupts import SignalGuard
from trailblaze.sim.episode.status import STATUSES
from trailblaze.sim.errors import InputError

__all__ = [
    "METRICS", "RESULT_COLUMNS", "STATUSES", "ResultsTable", "RunSpec", "SweepOutcome",
    "default_workers", "execute", "field_overrides", "load_result", "parse_seeds", "pending",
    "plan", "result_path", "row_of", "run_sweep", "summarize", "write_json_atomic",
]


@dataclass
class SweepOutcome:
    """What a sweep did."""

    rows: list[dict[str, Any]]
    """One row per run with a result (skipped ones included), sorted by scenario and seed."""
    skipped: int = 0
    ran: int = 0
    not_run: int = 0
    """Runs left unstarted because the sweep was interrupted."""
    interrupted: bool = False
    wall_time_s: float = 0.0
    summary: dict[str, Any] = field(default_factory=dict)

    @property
    def exit_code(self) -> int:
        """130 interrupted, 1 when a run failed (status error), else 0."""
        if self.interrupted:
            return 130
        return 1 if any(r["status"] == "error" for r in self.rows) else 0


def run_sweep(
    specs: Sequence[RunSpec],
    out_dir: str | Path,
    *,
    backend: str = "process",
    workers: int | None = None,
    address: str | None = None,
    retry_errors: bool = False,
    progress: bool = True,
    handle_signals: bool = True,
    fresh: bool = False,
    on_run: Callable[[RunSpec, dict[str, Any], int, int], None] | None = None,
) -> SweepOutcome:
    """Run every spec not already finished in ``out_dir``; writes the results table and summary.

    backend: "process" (local worker processes) or "ray". workers: parallel runs (default:
    CPU count; on a Ray cluster its CPUs decide). The caller's signals are handled here
    (first: stop after the current moves; second: KeyboardInterrupt) unless handle_signals
    is False. fresh: run every spec, reusing nothing stored. on_run(spec, summary, done,
    total) is called as each run finishes (``validate``'s line per run).
    """
    if backend not in ("process", "ray"):
        raise InputError(f"must be process or ray, got {backend!r}", field="--backend")
    t0 = time.perf_counter()
    out = Path(out_dir)
    workers = workers or default_workers()
    if workers < 1:
        raise InputError(f"must be >= 1, got {workers}", field="--workers")
    todo, stored = pending(specs, out, retry_errors, fresh)
    results = {(r["scenario"], int(r["seed"])): r for r in map(row_of, stored)}
    skipped = len(results)
    table = ResultsTable(out / "results.csv", list(results.values()))
    bar = None
    if progress:
        bar = console.progress(total=len(specs), initial=skipped, unit="run", desc="sweep")
    counts = {s: 0 for s in STATUSES}

    def on_result(spec: RunSpec, summary: dict[str, Any]) -> None:
        summary["sweep"] = spec.identity()
        if not summary.pop("transient", False):
            write_json_atomic(result_path(out, spec.name, spec.seed), summary)
        row = row_of(summary)
        results[(spec.name, spec.seed)] = row
        table.append(row)
        counts[row["status"]] = counts.get(row["status"], 0) + 1
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(" ".join(f"{k} {v}" for k, v in counts.items() if v),
                                refresh=False)
        if on_run is not None:
            on_run(spec, summary, len(results), len(specs))

    guard = SignalGuard(active=handle_signals)
    stop = guard.event
    not_run = 0
    hard = False
    try:
        with guard:
            if todo and backend == "process":
                not_run = process_backend(todo, workers, stop, on_result)
            elif todo:
                not_run = ray_backend(todo, workers, address, stop, on_result)
    except KeyboardInterrupt:
        hard = True
        not_run = len(specs) - len(results)
    finally:
        if bar is not None:
            bar.close()
        rows = sorted(results.values(), key=lambda r: (r["scenario"], int(r["seed"])))
        table.finish(rows)
    outcome = SweepOutcome(rows, skipped=skipped, ran=len(results) - skipped, not_run=not_run,
                           interrupted=stop.is_set() or hard,
                           wall_time_s=time.perf_counter() - t0)
    outcome.summary = {
        "backend": backend, "workers": workers, "runs": len(specs), "skipped": skipped,
        "ran": outcome.ran, "not_run": not_run, "interrupted": outcome.interrupted,
        "wall_time_s": outcome.wall_time_s, "scenarios": summarize(rows),
    }
    write_json_atomic(out / "summary.json", outcome.summary)
    return outcome
