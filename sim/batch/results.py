"""A sweep's results on disk: one summary JSON per run (written atomically), the results
table (``results.csv``) and the per-scenario summary (status counts, median and quartiles)."""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from trailblaze.policy.evaluation.stats import quartiles
from trailblaze.sim.batch.plan import RunSpec
from trailblaze.sim.episode.status import FINISHED, STATUSES

RESULT_COLUMNS = (
    "scenario", "seed", "status", "coverage", "decisions", "interventions", "collisions",
    "sim_time_s", "wall_time_s", "real_time_factor", "min_clearance_m", "error",
)
METRICS = RESULT_COLUMNS[3:11]
"""Numeric columns summarised per scenario (median and IQR)."""


def result_path(out_dir: str | Path, name: str, seed: int) -> Path:
    """Where a run's summary JSON lives."""
    return Path(out_dir) / "runs" / name / f"{seed}.json"


def load_result(path: Path, spec: RunSpec, retry_errors: bool = False) -> dict[str, Any] | None:
    """The stored result of ``spec`` if it is finished and still valid, else None."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("sweep") != spec.identity():
        return None
    if data.get("explorer_sha256", spec.explorer_sha256) != spec.explorer_sha256:
        return None  # the file changed between planning that run and its start
    status = data.get("status")
    if status not in STATUSES or status == "interrupted":
        return None
    if status == "error" and retry_errors:
        return None
    return data


def pending(specs: Sequence[RunSpec], out_dir: str | Path, retry_errors: bool = False,
            fresh: bool = False) -> tuple[list[RunSpec], list[dict[str, Any]]]:
    """(specs still to run, stored results of the others) for a sweep into ``out_dir``
    (``fresh``: every spec is still to run)."""
    todo: list[RunSpec] = []
    done: list[dict[str, Any]] = []
    if fresh:
        return list(specs), done
    for spec in specs:
        stored = load_result(result_path(out_dir, spec.name, spec.seed), spec, retry_errors)
        if stored is None:
            todo.append(spec)
        else:
            done.append(stored)
    return todo, done


def write_json_atomic(path: Path, data: Any) -> None:
    """Write JSON so that ``path`` is either absent, the old file or the whole new one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=2)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def row_of(summary: dict[str, Any]) -> dict[str, Any]:
    """The results.csv row of a run summary."""
    row = {k: summary.get(k) for k in RESULT_COLUMNS}
    err = summary.get("error")
    row["error"] = "" if err is None else str(err).replace("\n", " ")
    return row


def _quartiles(values: list[Any]) -> dict[str, float | None]:
    """Median and quartiles of the finite values (``policy.evaluation.stats``: each is one
    run's own figure, the ``lower`` method of the grid-world evaluation)."""
    return quartiles(v for v in (float(x) for x in values if x is not None) if math.isfinite(v))


def summarize(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per scenario: status counts and median / quartiles of every metric.

    Quartiles are over the runs that ended on their own (interrupted and error rows excluded).
    """
    out: dict[str, Any] = {}
    for name in sorted({r["scenario"] for r in rows}):
        mine = [r for r in rows if r["scenario"] == name]
        done = [r for r in mine if r["status"] in FINISHED]
        out[name] = {
            "runs": len(mine),
            "seeds": sorted(int(r["seed"]) for r in mine),
            "status": {s: sum(r["status"] == s for r in mine) for s in STATUSES},
            **{m: _quartiles([r[m] for r in done if r.get(m) is not None]) for m in METRICS},
        }
    return out


class ResultsTable:
    """results.csv: header and rows appended (flushed) as runs finish; ``finish`` sorts it."""

    def __init__(self, path: Path, rows: Iterable[dict[str, Any]] = ()) -> None:
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(path, "w", newline="", encoding="utf-8")  # noqa: SIM115 - long-lived
        self._w = csv.DictWriter(self._f, fieldnames=RESULT_COLUMNS)
        self._w.writeheader()
        for r in rows:
            self._w.writerow(r)
        self._f.flush()

    def append(self, row: dict[str, Any]) -> None:
        self._w.writerow(row)
        self._f.flush()

    def finish(self, rows: Sequence[dict[str, Any]]) -> None:
        """Close, then rewrite atomically, sorted by scenario and seed."""
        self._f.close()
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=RESULT_COLUMNS)
            w.writeheader()
            for r in rows:
                w.writerow(r)
        os.replace(tmp, self.path)
