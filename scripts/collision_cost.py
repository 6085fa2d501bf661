"""What the nominal forest's obstacles cost MuJoCo's collision detection per legged step.

    python -m scripts.collision_cost [CONTROL_STEPS]

Walks the legged robot straight ahead (0.3 m/s command, default 600 control steps) from the
start of nominal seed 4242 in three worlds and prints the CPU microseconds per control step
(physics and controller, nothing else): the nominal forest as built, the forest with every
obstacle's collision bits cleared (what ``CollisionMonitor(cull_far=True)`` does for the
obstacles out of reach), and the locomotion bench's walled box. Started before any
obstacle is near, so no contact differs between the worlds.
"""

from __future__ import annotations

import json
import sys
import time

import mujoco
import numpy as np

from trailblaze.sim.bench.locomotion import _world
from trailblaze.sim.episode.runner import build_setting
from trailblaze.sim.go1.model import place_robot
from trailblaze.sim.go1.walker import Walker
from trailblaze.sim.scenario.loading import load_scenario, override, resolve_scenario
from trailblaze.sim.world.assembly import build_world


def per_step_us(model: mujoco.MjModel, data: mujoco.MjData, steps: int) -> float:
    walker = Walker(model, data, "legged", prefix="go1/")
    walker.reset_controller()
    mujoco.mj_forward(model, data)
    cmd = np.array([0.3, 0.0, 0.0])
    for _ in range(50):  # into the trot
        walker.control_step(cmd)
    t = time.process_time()
    for _ in range(steps):
        walker.control_step(cmd)
    return 1e6 * (time.process_time() - t) / steps


def main(steps: int = 600) -> None:
    scenario = override(load_scenario(resolve_scenario("nominal")),
                        {"seed": 4242, "locomotion": "legged"})
    arena, start, _ = build_setting(scenario)
    xy = arena.grid.cell_center(*start)
    out = {}
    model, data, _ = build_world(arena, "legged", xy, 0.0, prefix="go1/")
    out["forest"] = per_step_us(model, data, steps)
    model, data, info = build_world(arena, "legged", xy, 0.0, prefix="go1/")
    obstacles = list(info.obstacles)
    model.geom_contype[obstacles] = 0
    model.geom_conaffinity[obstacles] = 0
    out["forest_obstacles_out"] = per_step_us(model, data, steps)
    box = _world("legged").compile()
    data = mujoco.MjData(box)
    place_robot(box, data, 0.0, 0.0, 0.0, "go1/")
    out["bench_box"] = per_step_us(box, data, steps)
    print(json.dumps({"us_per_control_step": {k: round(v, 1) for k, v in out.items()},
                      "obstacles": len(obstacles), "control_steps": steps}))


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:]))
