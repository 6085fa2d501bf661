"""Whole-run benchmarks: real-time factors of short nominal runs through the real runner."""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from trailblaze.sim.run.runner import run_scenario
from trailblaze.sim.run.scenario import load_scenario, override, resolve_scenario

SEED = 4242
"""The nominal world of the issue's whole-run measurements."""
DECISIONS = {"legged": 30, "planar": 300}
"""Decisions per whole run and mode (``quick``: a third)."""


def whole_run(locomotion: str, decisions: int, record: bool, seed: int = SEED) -> float:
    """Real-time factor (sim seconds per wall second, the summary's) of one nominal run."""
    scenario = override(load_scenario(resolve_scenario("nominal")),
                        {"seed": seed, "locomotion": locomotion,
                         "limits.max_decisions": decisions})
    with tempfile.TemporaryDirectory(prefix="trailblaze-bench-") as tmp:
        rrd = Path(tmp) / "run.rrd" if record else None
        result = run_scenario(scenario, rrd_path=rrd, handle_signals=False)
    return float(result.summary["real_time_factor"])


def run_benchmarks(quick: bool = False) -> dict[str, float]:
    """``real_time_factor_run_<mode>`` (no recording) and ``..._recorded`` (with one)."""
    out: dict[str, float] = {}
    for mode, n in DECISIONS.items():
        n = max(n // 3, 1) if quick else n
        out[f"real_time_factor_run_{mode}"] = whole_run(mode, n, record=False)
        out[f"real_time_factor_run_{mode}_recorded"] = whole_run(mode, n, record=True)
    return out


def run_ratios(figures: dict[str, float]) -> dict[str, float]:
    """Whole run over parts, per mode (the issue's must-show; targets >= 0.8 legged, >= 0.5
    planar) and recorded over not recorded (target >= 0.9), for the figures present."""
    out: dict[str, float] = {}
    for mode in DECISIONS:
        run, part = figures.get(f"real_time_factor_run_{mode}"), figures.get(
            f"real_time_factor_{mode}")
        rec = figures.get(f"real_time_factor_run_{mode}_recorded")
        if run and part:
            out[f"run_over_bench_{mode}"] = run / part
        if run and rec:
            out[f"recorded_over_unrecorded_{mode}"] = rec / run
    return out


def main() -> None:
    """CLI: print the whole-run figures as JSON."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="a third of the decisions")
    args = parser.parse_args()
    print(json.dumps(run_benchmarks(quick=args.quick), indent=2))


if __name__ == "__main__":
    main()
