"""The default robot.footprint_m holds the real legged Go1 while it walks cell moves (issue 14)."""

from __future__ import annotations

import warnings

import mujoco
import numpy as np

from trailblaze.sim.go1.model import flat_world_spec, place_robot
from trailblaze.sim.go1.walker import Walker, WalkerConfig
from trailblaze.sim.scenario.model import Robot

G = mujoco.mjtGeom


def _reach(model: mujoco.MjModel, data: mujoco.MjData, geoms: list[int], axis: int) -> float:
    """Largest distance [m] along world ``axis`` from the origin to any point of ``geoms``."""
    out = 0.0
    for g in geoms:
        t, s = model.geom_type[g], model.geom_size[g]
        r, p = data.geom_xmat[g].reshape(3, 3)[axis], float(data.geom_xpos[g][axis])
        if t == G.mjGEOM_SPHERE:
            e = s[0]
        elif t == G.mjGEOM_CAPSULE:
            e = abs(r[2]) * s[1] + s[0]
        elif t == G.mjGEOM_CYLINDER:
            e = abs(r[2]) * s[1] + s[0] * np.hypot(r[0], r[1])
        else:  # box (and the box bound of anything else)
            e = np.abs(r) @ (s if t == G.mjGEOM_BOX else model.geom_aabb[g][3:])
        out = max(out, abs(p) + float(e))
    return out


def test_default_footprint_holds_the_walking_body() -> None:
    # Seed 608 of the legged sga sweep: walking north beside a cylinder, the rear-left thigh
    # reached 0.41 m behind the trunk (thigh swing plus the yaw kick at the trot's start)
    # and touched a cylinder just outside the old 0.40 m half-length.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MuJoCo warns about an empty attach prefix
        model = flat_world_spec("legged").compile()
    data = mujoco.MjData(model)
    place_robot(model, data, 0.0, 0.0, 0.0)
    walker = Walker(model, data, "legged", WalkerConfig())
    body = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0
            and (model.geom_contype[g] or model.geom_conaffinity[g])]
    hx, hy = Robot().footprint_m
    walker.stand(0.3)
    # Along each path line (x = 0 walking north/south, then y = 0 walking east/west), the
    # body's reach across it must stay inside the footprint's half extent there.
    for axis, half, legs in ((0, hx, [(0, 1), (0, 2), (0, 1), (0, 0), (0, -1), (0, 0)]),
                             (1, hy, [(1, 0), (2, 0), (1, 0), (0, 0), (-1, 0), (0, 0)])):
        reach = [0.0]

        def look(axis: int = axis, reach: list[float] = reach) -> None:
            reach[0] = max(reach[0], _reach(model, data, body, axis))

        for xy in legs:
            assert walker.walk_to([xy], 20.0, look).status == "arrived"
        print(f"axis {axis}: reach {reach[0]:.3f} m, half extent {half} m")
        assert reach[0] < half, (axis, reach[0], half)
