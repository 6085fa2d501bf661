"""Whole-run cost of each locomotion stack: one physics run per stack of the same scenario and
seed, its real-time factor per wall second and per CPU second of this process (steadier on a
shared machine), and the MPC's QP time per solve.

    python -m scripts.stack_cost lab_6x5 --seed 100
"""

from __future__ import annotations

import argparse
import json
import time

from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.go1.stack import CONTROLLERS
from trailblaze.sim.scenario.loading import load_scenario, override, resolve_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--seed", type=int, default=100)
    ap.add_argument("--max-decisions", type=int, default=None)
    a = ap.parse_args()
    path = resolve_scenario(a.scenario)
    rows = []
    for c in CONTROLLERS:
        changes = {"seed": a.seed, "robot.controller": c, "locomotion": "legged"}
        if a.max_decisions is not None:
            changes["limits.max_decisions"] = a.max_decisions
        s = override(load_scenario(path), changes)
        c0 = time.process_time()
        summ = run_scenario(s, scenario_path=path, handle_signals=False).summary
        cpu = time.process_time() - c0
        steps = summ["sim_time_s"] / 0.02
        rows.append({"controller": c, "status": summ["status"], "coverage": summ["coverage"],
                     "decisions": summ["decisions"], "sim_time_s": round(summ["sim_time_s"], 2),
                     "real_time_factor": round(summ["real_time_factor"], 2),
                     "real_time_factor_cpu": round(summ["sim_time_s"] / cpu, 2),
                     "cpu_ms_per_control_step": round(1000.0 * cpu / steps, 3),
                     "mpc": summ.get("mpc")})
    print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
