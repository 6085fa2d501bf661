"""Where a sweep's runs execute: local worker processes or Ray tasks, and the worker side
(one torch thread per run, signals relayed by the parent, every failure a result row)."""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import threading
from collections.abc import Callable
from concurrent import futures
from typing import Any

from trailblaze.sim.batch.plan import RunSpec
from trailblaze.sim.batch.results import METRICS
from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.errors import InputError
from trailblaze.sim.scenario.loading import load_scenario, override

_THREAD_ENV = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
_POLL_S = 0.2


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


def _mp_context() -> Any:
    """forkserver (workers fork from a server that imported the runner once), else spawn."""
    if "forkserver" not in mp.get_all_start_methods():
        return mp.get_context("spawn")
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(["trailblaze.sim.episode.runner", "trailblaze.sim.scenario.loading"])
    return ctx



# ---------------------------------------------------------------------------- backends
def process_backend(todo: list[RunSpec], workers: int, stop: Any,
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


def ray_backend(todo: list[RunSpec], workers: int, address: str | None, stop: Any,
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
