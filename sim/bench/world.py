"""World benchmarks: LiDAR scan cost (both methods) and physics throughput in the nominal arena.

Run: ``python -m trailblaze.sim.bench.world`` (prints one JSON object).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

import mujoco
import numpy as np

from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.lidar import MujocoLidar, ring_sensor_ids
from trailblaze.sim.world.spec import ArenaSpec, CylinderField, Obstacles

NOMINAL = ArenaSpec(size_m=(50.0, 50.0), obstacles=Obstacles(cylinders=CylinderField(count=45)))
"""The paper's simulation: 50 x 50 m, 45 cylinders with r in [1, 3] m, boundary walls."""


def _median_s(fn: Callable[[], None], repeats: int, inner: int) -> float:
    """Median over ``repeats`` of the mean wall time of ``inner`` calls, seconds."""
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(inner):
            fn()
        out.append((time.perf_counter() - t) / inner)
    return float(np.median(out))


def world_benchmarks(seed: int = 0, steps: int = 2000, scans: int = 200) -> dict[str, float]:
    """Figures for the nominal arena, legged robot under PD hold at the central start.

    lidar_scan_ms*: one 360-beam, 5 m scan (default method = multiray). physics_steps_per_s*:
    mj_step rate without the rangefinder ring, with it parked (as built) and with it live.
    """
    rng = np.random.default_rng(seed)
    t = time.perf_counter()
    arena = build_arena(NOMINAL, rng)
    model, data, info = build_world(arena, "legged", rangefinder_beams=360, prefix="go1/")
    build_ms = (time.perf_counter() - t) * 1e3
    out: dict[str, float] = {"arena_build_ms": build_ms}
    for method in ("multiray", "rangefinder"):
        lidar = MujocoLidar(model, 360, 5.0, site=info.lidar_site, method=method)
        lidar.scan(data)
        out[f"lidar_scan_ms_{method}"] = (
            _median_s(lambda lidar=lidar: lidar.scan(data), 5, scans // 5) * 1e3
        )
    out["lidar_scan_ms"] = out["lidar_scan_ms_multiray"]

    def steps_per_s(m: mujoco.MjModel) -> float:
        d = mujoco.MjData(m)
        # Same start pose as build_world placed: copy the state, PD targets in ctrl.
        d.qpos[:] = data.qpos
        d.ctrl[:] = data.ctrl
        mujoco.mj_forward(m, d)
        for _ in range(200):  # settle onto the floor
            mujoco.mj_step(m, d)
        return 1.0 / _median_s(lambda: mujoco.mj_step(m, d), 5, max(steps // 5, 1))

    plain, _, _ = build_world(arena, "legged", prefix="go1/")
    out["physics_steps_per_s_nominal"] = steps_per_s(plain)
    out["physics_steps_per_s_nominal_ring_parked"] = steps_per_s(model)
    ids = ring_sensor_ids(model, info.lidar_site)
    model.sensor_needstage[ids] = int(mujoco.mjtStage.mjSTAGE_POS)
    out["physics_steps_per_s_nominal_ring_live"] = steps_per_s(model)
    model.sensor_needstage[ids] = int(mujoco.mjtStage.mjSTAGE_NONE)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args(argv)
    print(json.dumps(world_benchmarks(args.seed, args.steps), indent=2, sort_keys=True))


if __name__ == "__main__":
    main()
