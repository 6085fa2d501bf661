"""How much a LiDAR that takes its time skews a scan on the walking Go1.

    python -m scripts.lidar_skew [--period S] [--beams N] [--distance M]

The legged walker walks ``--distance`` metres along x across a closed 6 x 6 m room (walls
only) at its cruise speed, its LiDAR turning once per ``--period`` seconds
(``robot.lidar.scan_period_s``: each beam cast at its own time while the physics runs). At
every control step where a turn has just ended, the rolling scan is compared with an
instantaneous scan from the same pose: the per-beam range difference on hits, the LiDAR's
movement and turn between the turn's oldest beam and the reading, and the trunk speed.
Prints the figures while walking and while standing (after the walk), and the CPU time per
physics step of the same walk with and without the rolling LiDAR; JSON on the last line.
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np

from trailblaze.sim.go1.walker import Walker
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.lidar import MujocoLidar
from trailblaze.sim.world.spec import ArenaSpec


def _stats(v: list[float]) -> dict[str, float]:
    a = np.asarray(v, dtype=float)
    return {"median": round(float(np.median(a)), 4), "p95": round(float(np.quantile(a, 0.95)), 4),
            "max": round(float(a.max()), 4)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--period", type=float, default=0.1, help="scan period, s (default 0.1)")
    ap.add_argument("--beams", type=int, default=400, help="beams (default 400)")
    ap.add_argument("--distance", type=float, default=3.0, help="walk, metres (default 3)")
    a = ap.parse_args()
    x0 = 3.0 - a.distance / 2
    cost = {name: _walk_cost(x0, a, hook) for name, hook in (("without", False), ("with", True))}
    arena = build_arena(ArenaSpec(size_m=(6.0, 6.0)), np.random.default_rng(0))
    model, data, info = build_world(arena, "legged", (x0, 3.0), 0.0)
    walker = Walker(model, data, "legged", prefix=info.prefix)
    rolling = MujocoLidar(model, a.beams, 5.0, info.lidar_site, scan_period_s=a.period)
    instant = MujocoLidar(model, a.beams, 5.0, info.lidar_site)
    walker.physics_hooks.append(rolling.rolling)
    walker.stand(0.5)
    phase: dict[str, dict[str, list[float]]] = {}
    last_turn = [-1]

    def look(name: str) -> None:
        turn = int(np.floor(float(data.time) / a.period))
        if turn == last_turn[0]:
            return
        last_turn[0] = turn

        mujoco.mj_kinematics(model, data)
        r, s = rolling.scan(data), instant.scan(data)
        hit = r.hits & s.hits
        skew_m, skew_rad, _ = rolling.rolling.skew_at(float(data.time))
        out = phase.setdefault(name, {"range_diff_m": [], "skew_m": [], "skew_rad": [],
                                      "speed_mps": []})
        out["range_diff_m"].extend(np.abs(r.ranges[hit] - s.ranges[hit]).tolist())
        out["skew_m"].append(skew_m)
        out["skew_rad"].append(skew_rad)
        out["speed_mps"].append(float(walker.planar_speed()))

    res = walker.walk_to([(x0 + a.distance, 3.0)], 20.0, lambda: look("walking"))
    for _ in range(int(1.0 / walker.dt)):
        walker.control_step(np.zeros(3))
        look("standing")
    report = {"status": res.status, "period_s": a.period, "beams": a.beams,
              "cpu_us_per_physics_step": cost,
              **{name: {k: _stats(v) for k, v in fig.items()} for name, fig in phase.items()}}
    for name, fig in report.items():
        print(name, fig)
    print(json.dumps(report))


def _walk_cost(x0: float, a: argparse.Namespace, hook: bool) -> float:
    """CPU microseconds per physics step of the stand and walk, with or without the hook."""
    arena = build_arena(ArenaSpec(size_m=(6.0, 6.0)), np.random.default_rng(0))
    model, data, info = build_world(arena, "legged", (x0, 3.0), 0.0)
    walker = Walker(model, data, "legged", prefix=info.prefix)
    lid = MujocoLidar(model, a.beams, 5.0, info.lidar_site, scan_period_s=a.period,
                      tilt_with_body=True)
    if hook:
        walker.physics_hooks.append(lid.rolling)
    t = time.process_time()
    walker.stand(0.5)
    walker.walk_to([(x0 + a.distance, 3.0)], 20.0)
    return round((time.process_time() - t) / (data.time / model.opt.timestep) * 1e6, 1)


if __name__ == "__main__":
    main()
