"""Where a whole run's time goes against the bench's: physics in each world, and the rest.

    python -m scripts.physics_share [LEGGED_DECISIONS] [PLANAR_DECISIONS]

Times every ``mujoco.mj_step`` call (process CPU time) during a whole nominal run
(``sim/bench/runs.py``'s ``whole_run``, seed 4242, no recording; defaults 30 legged and 150
planar decisions) and during the locomotion bench's 40 random moves (``sim/bench/
locomotion.py``: the walled 12 x 12 m box), after a warm-up of both. Prints one JSON line per
part: CPU seconds, the physics share, microseconds per physics step, the mean contact count
and the CPU seconds outside physics per control step. The ratio of the whole run's real-time
factor to the bench's is bounded by the two worlds' physics cost per step (the nominal
forest's 45 cylinders make every step dearer than the box's four walls) before any of the
run's own work.
"""

from __future__ import annotations

import json
import sys
import time

import mujoco
import numpy as np

from trailblaze.sim.bench.locomotion import _random_moves
from trailblaze.sim.bench.runs import whole_run
from trailblaze.sim.go1.model import SIM_TIMESTEP_S
from trailblaze.sim.go1.walker import WalkerConfig


def main(legged: int = 30, planar: int = 150) -> None:
    whole_run("planar", 1, record=False)
    whole_run("legged", 2, record=False)
    _random_moves("legged", 2, np.random.default_rng(1), True)
    step = mujoco.mj_step
    acc = {"t": 0.0, "steps": 0, "calls": 0, "ncon": 0}

    def timed(m: mujoco.MjModel, d: mujoco.MjData, nstep: int = 1) -> None:
        t = time.process_time()
        step(m, d, nstep=nstep)
        acc["t"] += time.process_time() - t
        acc["steps"] += nstep
        acc["calls"] += 1
        acc["ncon"] += d.ncon

    cfg = WalkerConfig()
    legged_dt, planar_dt = cfg.control_dt_s, cfg.planar_control_dt_s
    parts = (
        ("run legged", legged_dt, lambda: whole_run("legged", legged, record=False)),
        ("bench legged", legged_dt,
         lambda: _random_moves("legged", 40, np.random.default_rng(12345), True)),
        ("run planar", planar_dt, lambda: whole_run("planar", planar, record=False)),
        ("bench planar", planar_dt,
         lambda: _random_moves("planar", 40, np.random.default_rng(12345), True)),
    )
    for name, control_dt, fn in parts:
        acc.update(t=0.0, steps=0, calls=0, ncon=0)
        mujoco.mj_step = timed
        try:
            c0 = time.process_time()
            fn()
            cpu = time.process_time() - c0
        finally:
            mujoco.mj_step = step
        control_steps = acc["steps"] * SIM_TIMESTEP_S / control_dt
        print(json.dumps({
            "part": name, "cpu_s": round(cpu, 3), "physics_s": round(acc["t"], 3),
            "physics_share": round(acc["t"] / cpu, 3),
            "us_per_physics_step": round(1e6 * acc["t"] / acc["steps"], 2),
            "mean_contacts": round(acc["ncon"] / max(acc["calls"], 1), 2),
            "other_us_per_control_step": round(1e6 * (cpu - acc["t"]) / control_steps, 1),
        }), flush=True)


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
