"""Whole-run benchmarks: real-time factors of short nominal runs through the real runner."""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.scenario.loading import load_scenario, override, resolve_scenario

SEED = 4242
"""The nominal world of the issue's whole-run measurements."""
DECISIONS = {"legged": 30, "planar": 300}
"""Decisions per whole run and mode (``quick``: a third)."""


BENCH_EXPLORER = "utility"
"""The explorer of the whole runs unless named: ``utility`` since 590e89b, kept when the
scenarios' default became ``tour`` so the bench's figures stay comparable across commits
(the bench measures the harness, not the explorer)."""


def whole_run(locomotion: str, decisions: int, record: bool, seed: int = SEED,
              explorer: str | None = None) -> dict[str, float]:
    """One nominal run (``explorer``: ``BENCH_EXPLORER`` unless named): ``rtf`` (sim
    seconds per wall second, the summary's), ``rtf_cpu``
    (per CPU second of this process, all its threads: steadier on a shared machine),
    ``wall_s``, ``cpu_s``, ``sim_s``."""
    fields: dict[str, object] = {"seed": seed, "locomotion": locomotion,
                                 "limits.max_decisions": decisions}
    fields["explorer.name"] = explorer or BENCH_EXPLORER
    scenario = override(load_scenario(resolve_scenario("nominal")), fields)
    with tempfile.TemporaryDirectory(prefix="trailblaze-bench-") as tmp:
        rrd = Path(tmp) / "run.rrd" if record else None
        cpu0 = time.process_time()
        result = run_scenario(scenario, rrd_path=rrd, handle_signals=False)
        cpu = time.process_time() - cpu0
    s = result.summary
    return {"rtf": float(s["real_time_factor"]), "rtf_cpu": s["sim_time_s"] / max(cpu, 1e-9),
            "wall_s": float(s["wall_time_s"]), "cpu_s": cpu, "sim_s": float(s["sim_time_s"])}


def run_benchmarks(quick: bool = False) -> dict[str, float]:
    """``real_time_factor_run_<mode>`` (no recording) and ``..._recorded`` (with one)."""
    out: dict[str, float] = {}
    # Warm: the first run pays for imports, numba's caches and rerun's first conversions.
    whole_run("planar", 1, record=False)
    whole_run("planar", 1, record=True)
    for mode, n in DECISIONS.items():
        n = max(n // 3, 1) if quick else n
        plain, rec = whole_run(mode, n, record=False), whole_run(mode, n, record=True)
        out[f"real_time_factor_run_{mode}"] = plain["rtf"]
        out[f"real_time_factor_run_{mode}_recorded"] = rec["rtf"]
        out[f"real_time_factor_run_{mode}_cpu"] = plain["rtf_cpu"]
        out[f"real_time_factor_run_{mode}_recorded_cpu"] = rec["rtf_cpu"]
    return out


def run_ratios(figures: dict[str, float]) -> dict[str, float]:
    """Whole run over parts, per mode (the issue's must-show; targets >= 0.8 legged, >= 0.5
    planar) and recorded over not recorded (target >= 0.9), for the figures present."""
    out: dict[str, float] = {}
    for mode in DECISIONS:
        for cpu in ("", "_cpu"):  # wall clock; per CPU second of the process (load-steady)
            run = figures.get(f"real_time_factor_run_{mode}{cpu}")
            part = figures.get(f"real_time_factor_{mode}{cpu}")
            rec = figures.get(f"real_time_factor_run_{mode}_recorded{cpu}")
            if run and part:
                out[f"run_over_bench_{mode}{cpu}"] = run / part
            if run and rec:
                out[f"recorded_over_unrecorded_{mode}{cpu}"] = rec / run
    return out


def main() -> None:
    """CLI: one JSON line per whole run (legged and planar, without and with a recording).

    It needs only the runner and the scenario loader, so it also measures an older checkout
    side by side: ``PYTHONPATH=/path/to/old python sim/bench/runs.py``.
    """
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--legged", type=int, default=DECISIONS["legged"], metavar="N",
                        help="decisions of the legged runs (0: none)")
    parser.add_argument("--planar", type=int, default=DECISIONS["planar"], metavar="N",
                        help="decisions of the planar runs (0: none)")
    parser.add_argument("--explorer", default=None, metavar="E",
                        help="explorer of the runs (default utility, the bench's since 590e89b; "
                             "runs measured before it used sga)")
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    whole_run("planar", 1, record=False, explorer=args.explorer)  # imports and caches warm
    whole_run("planar", 1, record=True, explorer=args.explorer)
    for mode, n in (("legged", args.legged), ("planar", args.planar)):
        for record in (False, True) if n > 0 else ():
            r = whole_run(mode, n, record, explorer=args.explorer)
            print(json.dumps({"mode": mode, "decisions": n, "recorded": record,
                              "explorer": args.explorer, **r}), flush=True)


if __name__ == "__main__":
    main()
