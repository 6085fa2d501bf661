"""Tests of the collision monitor: persistent contacts are one event, separate touches two."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.world.arena import build_arena, build_world
from trailblaze.sim.world.collisions import CollisionMonitor
from trailblaze.sim.world.spec import ArenaSpec, ExplicitObstacle, Obstacles

SPEC = ArenaSpec(size_m=(8.0, 6.0), obstacles=Obstacles(explicit=(
    ExplicitObstacle(shape="cylinder", center_m=(5.5, 3.5), radius_m=0.5),)))
CONTROL_STEPS = 5  # physics steps per control step (0.02 s)


@pytest.fixture()
def pushed() -> tuple:
    arena = build_arena(SPEC, np.random.default_rng(0))
    model, data, info = build_world(arena, "planar", (3.5, 3.5), 0.0)
    return model, data, info, CollisionMonitor(model, info.obstacles)


def _drive(model, data, monitor, vx: float, vy: float, seconds: float) -> None:
    ax, ay = (model.actuator(n).id for n in C.PLANAR_ACTUATORS[:2])
    data.ctrl[ax], data.ctrl[ay] = vx, vy
    for _ in range(int(round(seconds / (CONTROL_STEPS * model.opt.timestep)))):
        for _ in range(CONTROL_STEPS):
            mujoco.mj_step(model, data)
        monitor.update(data)


def test_persistent_contact_is_one_event(pushed: tuple) -> None:
    model, data, info, mon = pushed
    _drive(model, data, mon, 0.5, 0.0, 5.0)  # reaches the cylinder after ~2.5 s, keeps pushing
    assert mon.in_contact
    assert mon.count == 1
    ev = mon.events[0]
    assert ev.obstacle == "cylinder_0"
    robot_bodies = {
        model.body(int(model.geom_bodyid[g])).name
        for g in np.flatnonzero(model.geom_group == C.ROBOT_GEOM_GROUP)
    }
    assert ev.body in robot_bodies and set(ev.bodies) <= robot_bodies
    assert math.hypot(ev.position[0] - 5.5, ev.position[1] - 3.5) == pytest.approx(0.5, abs=0.02)
    assert 1.0 < ev.time < 5.0
    assert model.geom(ev.obstacle_geom).name == "cylinder_0"
    assert model.geom_group[ev.robot_geom] == C.ROBOT_GEOM_GROUP


def test_two_separate_touches_are_two_events(pushed: tuple) -> None:
    model, data, info, mon = pushed
    _drive(model, data, mon, 0.5, 0.0, 4.0)
    _drive(model, data, mon, -0.5, 0.0, 1.0)
    assert not mon.in_contact and mon.count == 1
    _drive(model, data, mon, 0.5, 0.0, 2.0)
    assert mon.count == 2
    assert mon.events[1].time > mon.events[0].time + 1.0


def test_walls_count_and_free_motion_does_not(pushed: tuple) -> None:
    model, data, info, mon = pushed
    _drive(model, data, mon, 0.0, 0.4, 1.0)  # free space: no event
    assert mon.count == 0
    _drive(model, data, mon, 0.0, 0.5, 5.0)  # into the north wall
    assert [e.obstacle for e in mon.events] == ["wall_north"]
    assert mon.events[0].position[1] == pytest.approx(6.0, abs=0.02)
    mon.reset()
    assert mon.count == 0 and not mon.in_contact


def test_feet_on_the_floor_are_not_collisions() -> None:
    arena = build_arena(SPEC, np.random.default_rng(0))
    model, data, info = build_world(arena, "legged", (2.5, 2.5), 0.0)
    mon = CollisionMonitor(model)  # default obstacle set: world geoms with the obstacle bit
    assert set(np.flatnonzero(mon.is_obstacle)) == set(info.obstacles)
    for _ in range(50):
        for _ in range(CONTROL_STEPS):
            mujoco.mj_step(model, data)
        mon.update(data)
    assert data.ncon > 0  # the feet touch the floor
    assert mon.count == 0
