"""The collision monitor's clearance under a table top: the vertical gap in its pair bounds
skips the top's exact distances without changing the clearance it finds."""

from __future__ import annotations

import json

import mujoco
import numpy as np

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.collisions import CLEARANCE_CAP_M, CollisionMonitor
from trailblaze.sim.world.spec import ArenaSpec


def test_clearance_under_a_table_is_the_exact_minimum() -> None:
    spec = ArenaSpec.model_validate_json(json.dumps({
        "kind": "indoor", "size_m": [16.0, 12.0], "cell_size_m": 0.5,
        "indoor": {"furniture": {"tables_per_room": [1, 1], "chairs_per_table": 0}}}))
    arena = build_arena(spec, np.random.default_rng(2))
    top = arena.tops[0]
    model, data, info = build_world(arena, "planar", top[:2], 0.0)
    mujoco.mj_forward(model, data)
    trunk = model.body(C.TRUNK_BODY).id
    mon = CollisionMonitor(model, info.obstacles.keys(), trunk_body=trunk)
    mon.update(data)
    robot = np.flatnonzero(model.geom_group == C.ROBOT_GEOM_GROUP)
    fromto = np.zeros(6)
    exact = min(mujoco.mj_geomDistance(model, data, int(r), int(o), CLEARANCE_CAP_M, fromto)
                for r in robot for o in info.obstacles)
    assert mon._raised  # the top is off the ground: the gap bound is in use
    assert mon.min_clearance is not None
    assert abs(mon.min_clearance - exact) < 1e-9
