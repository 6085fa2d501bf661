"""Sweeps: every scenario x seed as an independent physics run, on local processes or on Ray.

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

import csv
import hashlib
import json
import math
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent import futures
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from trailblaze.sim.errors import InputError

RESULT_COLUMNS = (
    "scenario", "seed", "status", "coverage", "decisions", "interventions", "collisions",
    "sim_time_s", "wall_time_s", "real_time_factor", "error",
)
METRICS = RESULT_COLUMNS[3:10]
"""Numeric columns summarised per scenario (median and IQR)."""
STATUSES = ("target_reached", "budget_spent", "fell", "interrupted", "error")
_THREAD_ENV = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
_POLL_S = 0.2


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a scenario file at a seed, with the sweep's field overrides."""

    scenario_path: str
    """Absolute path of the scenario YAML (workers read it; on Ray every node needs it)."""
    name: str
    """The scenario's name (folder of its results)."""
    seed: int
    """Seed; replaces the scenario's own."""
    overrides: tuple[tuple[str, Any], ...] = ()
    """Dotted scenario fields and values (``limits.max_decisions``...), applied after the seed."""
    scenario_sha256: str = ""
    """sha256 of the scenario file's bytes when the sweep was planned."""
    rrd_path: str | None = None
    """Recording to write, or None."""

    def identity(self) -> dict[str, Any]:
        """What a stored result must match to be reused by a resumed sweep."""
        return {"scenario_sha256": self.scenario_sha256, "seed": self.seed,
                "overrides": {k: v for k, v in self.overrides}}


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


# ---------------------------------------------------------------------------- planning
def parse_seeds(text: str) -> range:
    """``"A:B"`` -> seeds A..B-1 (half-open, like Python); ``"N"`` -> just N."""
    a, sep, b = text.partition(":")
    try:
        lo = int(a)
        hi = int(b) if sep else lo + 1
    except ValueError:
        raise InputError(f"must be A:B (seeds A to B-1) or N, got {text!r}",
                         field="--seeds") from None
    if lo < 0 or hi <= lo:
        raise InputError(f"need 0 <= A < B, got {text!r}", field="--seeds")
    return range(lo, hi)


def field_overrides(explorer: str | None = None, locomotion: str | None = None,
                    max_decisions: int | None = None, greedy: bool = False) -> dict[str, Any]:
    """Scenario field overrides of the sweep's command-line options (as ``trailblaze run``)."""
    out: dict[str, Any] = {}
    if explorer is not None:
        if explorer.endswith(".pt") or "/" in explorer:
            out["explorer.name"] = "sga"
            out["explorer.checkpoint"] = str(Path(explorer).resolve())
        else:
            out["explorer.name"] = explorer
            out["explorer.checkpoint"] = None
    if locomotion is not None:
        out["locomotion"] = locomotion
    if greedy:
        out["explorer.greedy"] = True
    if max_decisions is not None:
        out["limits.max_decisions"] = max_decisions
    return out


def plan(paths: Sequence[str | Path], seeds: Iterable[int], overrides: dict[str, Any],
         out_dir: str | Path, recordings: bool = False) -> list[RunSpec]:
    """Every scenario x seed; scenario files and overrides are validated here (InputError)."""
    from trailblaze.sim.run.scenario import load_scenario, override

    seeds = list(seeds)
    out = Path(out_dir).resolve()
    specs: list[RunSpec] = []
    names: dict[str, str] = {}
    for path in paths:
        s = load_scenario(path)
        try:
            first = override(s, {**overrides, "seed": seeds[0]}, file="command line")
        except InputError as err:
            raise InputError(str(err).split(": ", 2)[-1], file=str(path),
                             field=f"override {err.field}") from None
        _check_checkpoint(first, Path(path))
        if s.name in names:
            raise InputError(f"two scenarios are named {s.name!r} ({names[s.name]} and {path}); "
                             "results are filed by name", file=str(path), field="name")
        names[s.name] = str(path)
        p = Path(path).resolve()
        sha = hashlib.sha256(p.read_bytes()).hexdigest()
        for seed in seeds:
            rrd = out / "recordings" / s.name / f"{seed}.rrd" if recordings else None
            specs.append(RunSpec(str(p), s.name, seed, tuple(overrides.items()), sha,
                                 str(rrd) if rrd else None))
    return specs


def _check_checkpoint(s: Any, path: Path) -> None:
    """A GNN explorer's checkpoint must exist before a sweep starts (every run would fail)."""
    if s.explorer.name not in ("sga", "sga-paper"):
        return
    from trailblaze.sim.run.setup import resolve_checkpoint

    ckpt = resolve_checkpoint(s, path.resolve().parent)
    if not ckpt.is_file():
        raise InputError(f"checkpoint {str(ckpt)!r} does not exist", file=str(path),
                         field="explorer.checkpoint")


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
    status = data.get("status")
    if status not in STATUSES or status == "interrupted":
        return None
    if status == "error" and retry_errors:
        return None
    return data


def pending(specs: Sequence[RunSpec], out_dir: str | Path,
            retry_errors: bool = False) -> tuple[list[RunSpec], list[dict[str, Any]]]:
    """(specs still to run, stored results of the others) for a sweep into ``out_dir``."""
    todo: list[RunSpec] = []
    done: list[dict[str, Any]] = []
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


def default_workers() -> int:
    """CPUs this process may use (the affinity mask where the OS has one)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


# ---------------------------------------------------------------------------- worker side
_STOP: Any = None  # multiprocessing.Event of the parent, in process-pool workers


def _limit_threads() -> None:
    for k in _THREAD_ENV:
        os.environ[k] = "1"
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)


def _init_worker(stop: Any) -> None:
    """Process-pool worker set-up: one torch thread, own process group, signals via ``stop``."""
    global _STOP
    _STOP = stop
    _limit_threads()
    if hasattr(os, "setpgrp"):
        os.setpgrp()  # a terminal's Ctrl-C reaches the parent only; it tells the workers
    # Idle workers ignore signals; run_scenario installs its own handlers while it runs.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _empty_summary(spec: RunSpec, status: str, message: str) -> dict[str, Any]:
    """A summary for a run that produced none (input error, crash); metrics are null."""
    ov = dict(spec.overrides)
    return {
        "scenario": spec.name, "scenario_sha256": spec.scenario_sha256, "seed": spec.seed,
        "explorer": ov.get("explorer.checkpoint") or ov.get("explorer.name"),
        "locomotion": ov.get("locomotion"), "status": status,
        **{k: None for k in METRICS}, "reason": message,
    }


def execute(spec: RunSpec, stop: Any = None, handle_signals: bool = True) -> dict[str, Any]:
    """Run one spec (in a worker); returns its summary with ``error``; never raises.

    ``stop``: an object with ``is_set()``; when set, the run ends after its current move
    (status interrupted), and a run not yet started is not started (``not_started``).
    """
    stop = stop if stop is not None else _STOP
    if stop is not None and stop.is_set():
        return {"not_started": True}
    _limit_threads()
    try:
        from trailblaze.sim.run.runner import run_scenario
        from trailblaze.sim.run.scenario import load_scenario, override

        s = load_scenario(spec.scenario_path)
        s = override(s, {"seed": spec.seed, **dict(spec.overrides)}, file="sweep")
        on_progress = None
        if stop is not None:
            sent = [False]
            main = threading.current_thread() is threading.main_thread()

            def on_progress(_p: Any) -> None:
                if stop.is_set() and not sent[0] and main and handle_signals:
                    sent[0] = True
                    os.kill(os.getpid(), signal.SIGINT)  # the runner's own stop path

        result = run_scenario(s, scenario_path=spec.scenario_path, rrd_path=spec.rrd_path,
                              on_progress=on_progress, handle_signals=handle_signals)
        summary = dict(result.summary)
        summary["error"] = result.error
    except InputError as err:
        summary = _empty_summary(spec, "error", str(err))
        summary["error"] = str(err)
    except KeyboardInterrupt:
        summary = _empty_summary(spec, "interrupted", "interrupted before the run began")
        summary["error"] = None
    except Exception as err:  # recorded in the table; the other runs go on
        msg = f"{type(err).__name__}: {err}".splitlines()[0]
        summary = _empty_summary(spec, "error", msg)
        summary["error"] = msg
    return summary


def _transient(spec: RunSpec, err: BaseException) -> dict[str, Any]:
    """An error row for a run whose worker died: in the table, but not stored (resumed)."""
    msg = f"{type(err).__name__}: {err}".splitlines()[0]
    return {**_empty_summary(spec, "error", msg), "error": msg, "transient": True}


def _ray_execute(spec: RunSpec) -> dict[str, Any]:
    """Ray task body (one CPU, one torch thread; Ray owns the worker's signals)."""
    return execute(spec, stop=None, handle_signals=False)


# ---------------------------------------------------------------------------- results
def row_of(summary: dict[str, Any]) -> dict[str, Any]:
    """The results.csv row of a run summary."""
    row = {k: summary.get(k) for k in RESULT_COLUMNS}
    err = summary.get("error")
    row["error"] = "" if err is None else str(err).replace("\n", " ")
    return row


def _quantiles(values: list[float]) -> dict[str, float | None]:
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    if not v:
        return {"median": None, "q1": None, "q3": None}
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return {"median": float(med), "q1": float(q1), "q3": float(q3)}


def summarize(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per scenario: status counts and median / quartiles of every metric.

    Quartiles are over the runs that ended on their own (interrupted and error rows excluded).
    """
    out: dict[str, Any] = {}
    for name in sorted({r["scenario"] for r in rows}):
        mine = [r for r in rows if r["scenario"] == name]
        done = [r for r in mine if r["status"] not in ("interrupted", "error")]
        out[name] = {
            "runs": len(mine),
            "seeds": sorted(int(r["seed"]) for r in mine),
            "status": {s: sum(r["status"] == s for r in mine) for s in STATUSES},
            **{m: _quantiles([r[m] for r in done]) for m in METRICS},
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


class _ParentSignals:
    """First SIGINT / SIGTERM sets ``event``; a second raises KeyboardInterrupt."""

    def __init__(self, event: Any) -> None:
        self.event = event
        self.name = ""
        self._old: dict[int, Any] = {}
        self.active = threading.current_thread() is threading.main_thread()

    def __enter__(self) -> _ParentSignals:
        if self.active:
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum: int, _frame: Any) -> None:
        if self.event.is_set():
            raise KeyboardInterrupt
        self.name = signal.Signals(signum).name
        self.event.set()

    def __exit__(self, *exc: object) -> None:
        for sig, h in self._old.items():
            signal.signal(sig, h)


def _mp_context() -> Any:
    """forkserver (workers fork from a server that imported the runner once), else spawn."""
    if "forkserver" not in mp.get_all_start_methods():
        return mp.get_context("spawn")
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(["trailblaze.sim.run.runner", "trailblaze.sim.run.scenario"])
    return ctx


# ---------------------------------------------------------------------------- backends
def _process_backend(todo: list[RunSpec], workers: int, stop: Any,
                     on_result: Callable[[RunSpec, dict[str, Any]], None]) -> int:
    """Run ``todo`` on a local process pool; returns how many were never started."""
    ctx = _mp_context()
    worker_stop = ctx.Event()
    pool = futures.ProcessPoolExecutor(max_workers=max(1, min(workers, len(todo))),
                                       mp_context=ctx, initializer=_init_worker,
                                       initargs=(worker_stop,))
    pending = {pool.submit(execute, spec): spec for spec in todo}
    not_run = 0
    try:
        while pending:
            if stop.is_set() and not worker_stop.is_set():
                worker_stop.set()
                for f in pending:
                    f.cancel()
            done, _ = futures.wait(pending, timeout=_POLL_S,
                                   return_when=futures.FIRST_COMPLETED)
            for f in done:
                spec = pending.pop(f)
                if f.cancelled():
                    not_run += 1
                    continue
                try:
                    summary = f.result()
                except Exception as err:  # a worker died (killed, out of memory)
                    summary = _transient(spec, err)
                if summary.get("not_started"):
                    not_run += 1
                    continue
                on_result(spec, summary)
    except KeyboardInterrupt:  # second signal: stop now
        not_run += len(pending)
        for p in list(getattr(pool, "_processes", {}).values()):
            p.kill()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True, cancel_futures=True)
    return not_run


def _ray_backend(todo: list[RunSpec], workers: int, address: str | None, stop: Any,
                 on_result: Callable[[RunSpec, dict[str, Any]], None]) -> int:
    """Run ``todo`` as Ray tasks (local instance, or the cluster at ``address``)."""
    try:
        import ray
    except ImportError:
        raise InputError("Ray is not installed; install it with pip install 'trailblaze[ray]'",
                         field="--backend ray") from None
    started = not ray.is_initialized()
    if started:  # Ray sets OMP_NUM_THREADS to a task's num_cpus; _ray_execute limits torch
        try:
            if address:
                ray.init(address=address, log_to_driver=False)
            else:
                ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        except Exception as err:  # ConnectionError, or Ray's own for a bad address
            raise InputError(f"cannot start or reach Ray: {err}".splitlines()[0],
                             field="--address" if address else "--backend ray") from None
    task = ray.remote(num_cpus=1, max_retries=0)(_ray_execute)
    pending = {task.remote(spec): spec for spec in todo}
    not_run = 0
    cancelled = False
    try:
        while pending:
            if stop.is_set() and not cancelled:
                cancelled = True
                for ref in pending:
                    ray.cancel(ref)
            done, _ = ray.wait(list(pending), num_returns=1, timeout=_POLL_S)
            for ref in done:
                spec = pending.pop(ref)
                try:
                    summary = ray.get(ref)
                except ray.exceptions.TaskCancelledError:
                    not_run += 1
                    continue
                except Exception as err:  # a worker or node died
                    summary = _transient(spec, err)
                on_result(spec, summary)
    except KeyboardInterrupt:
        not_run += len(pending)
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    finally:
        if started:
            ray.shutdown()
    return not_run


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
) -> SweepOutcome:
    """Run every spec not already finished in ``out_dir``; writes the results table and summary.

    backend: "process" (local worker processes) or "ray". workers: parallel runs (default:
    CPU count; on a Ray cluster its CPUs decide). The caller's signals are handled here
    (first: stop after the current moves; second: KeyboardInterrupt) unless handle_signals
    is False.
    """
    if backend not in ("process", "ray"):
        raise InputError(f"must be process or ray, got {backend!r}", field="--backend")
    t0 = time.perf_counter()
    out = Path(out_dir)
    workers = workers or default_workers()
    if workers < 1:
        raise InputError(f"must be >= 1, got {workers}", field="--workers")
    todo, stored = pending(specs, out, retry_errors)
    results = {(r["scenario"], int(r["seed"])): r for r in map(row_of, stored)}
    skipped = len(results)
    table = ResultsTable(out / "results.csv", list(results.values()))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(specs), initial=skipped, unit="run", desc="sweep",
                   dynamic_ncols=True, file=sys.stderr)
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

    stop = threading.Event()
    guard = _ParentSignals(stop) if handle_signals else None
    not_run = 0
    hard = False
    try:
        if guard is not None:
            guard.__enter__()
        if todo:
            if backend == "process":
                not_run = _process_backend(todo, workers, stop, on_result)
            else:
                not_run = _ray_backend(todo, workers, address, stop, on_result)
    except KeyboardInterrupt:
        hard = True
        not_run = len(specs) - len(results)
    finally:
        if guard is not None:
            guard.__exit__()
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
