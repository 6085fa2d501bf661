"""Tests of the collision monitor: persistent contacts are one event, separate touches two."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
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


def _exhaustive_clearance(model, data, mon: CollisionMonitor) -> float:
    best = np.inf
    for og in np.flatnonzero(mon.is_obstacle):
        for rg in mon._robot_geoms:
            best = min(best, mujoco.mj_geomDistance(model, data, int(rg), int(og), 10.0, None))
    return float(best)


@pytest.mark.parametrize("kernels", [True, False], ids=["numba", "numpy"])
def test_clearance_equals_the_exhaustive_minimum_along_a_drive(monkeypatch, kernels) -> None:
    from trailblaze.sim.world import clearance_kernels

    monkeypatch.setattr(clearance_kernels, "ENABLED", kernels)
    arena = build_arena(SPEC, np.random.default_rng(0))
    model, data, info = build_world(arena, "planar", (3.0, 3.0), 0.0)
    trunk = model.body(C.TRUNK_BODY).id
    mon = CollisionMonitor(model, info.obstacles, trunk_body=trunk)
    ax, ay = (model.actuator(n).id for n in C.PLANAR_ACTUATORS[:2])
    data.ctrl[ax], data.ctrl[ay] = 0.3, 0.1  # towards the cylinder, stopping short of it
    mujoco.mj_forward(model, data)
    truth = np.inf
    for _ in range(150):
        for _ in range(CONTROL_STEPS):
            mujoco.mj_step(model, data)
        mon.update(data)
        truth = min(truth, _exhaustive_clearance(model, data, mon))
    assert mon.count == 0 and truth < 1.0
    assert mon.min_clearance == pytest.approx(truth, abs=1e-9)


def test_a_touch_makes_the_clearance_negative(pushed: tuple) -> None:
    model, data, info, _ = pushed
    mon = CollisionMonitor(model, info.obstacles, trunk_body=model.body(C.TRUNK_BODY).id)
    _drive(model, data, mon, 0.5, 0.0, 4.0)
    assert mon.count == 1 and mon.min_clearance is not None and mon.min_clearance <= 0
    ev = mon.events[0]
    assert ev.peak_penetration_m >= -mon.min_clearance - 1e-12 >= 0
    assert ev.duration_s > 1.0  # pushing since ~2.5 s


def test_a_flickering_touch_is_one_event_with_its_duration(pushed: tuple) -> None:
    model, data, info, mon = pushed
    _drive(model, data, mon, 0.5, 0.0, 3.0)
    assert mon.count == 1
    breaks = 0
    for _ in range(6):  # off and on again within the gap: the same contact episode
        _drive(model, data, mon, -0.5, 0.0, 0.04)
        breaks += not mon.in_contact
        _drive(model, data, mon, 0.5, 0.0, 0.12)
        assert mon.in_contact
    assert breaks == 6  # the touch really broke each time
    assert mon.count == 1
    assert mon.events[0].duration_s > 0.9


class _Counting(CollisionMonitor):
    """The monitor, counting the physics steps it was shown."""

    looked = 0

    def after_physics_step(self, data: mujoco.MjData) -> None:
        self.looked += 1
        super().after_physics_step(data)


def _walk(hooked: bool) -> tuple[np.ndarray, int, int]:
    from trailblaze.sim.go1.walker import Walker

    arena = build_arena(SPEC, np.random.default_rng(0))
    model, data, info = build_world(arena, "planar", (4.5, 3.5), 0.0)
    walker = Walker(model, data, "planar")
    mon = _Counting(model, info.obstacles, trunk_body=model.body(C.TRUNK_BODY).id)
    if hooked:
        walker.physics_hooks.append(mon)
    walker.reset_controller()
    walker.walk_to([(5.0, 3.5), (4.5, 4.5)], 10.0, lambda: mon.update(data))
    return data.qpos.copy(), mon.looked, walker.n_sub


def test_physics_rate_sampling_changes_no_trajectory() -> None:
    """With the monitor as the walker's physics hook the robot moves exactly as without it,
    and near the cylinder every physics step is looked at."""
    plain, _, _ = _walk(False)
    hooked, looked, n_sub = _walk(True)
    assert np.array_equal(plain, hooked)
    assert looked > n_sub


def test_kernels_give_the_numpy_clearance_of_a_legged_walk(monkeypatch) -> None:
    """The compiled pair search gives the numpy reference's clearance at every control step
    of a legged walk past a cylinder (legs swinging: many candidate pairs)."""
    from trailblaze.sim.go1.walker import Walker, WalkerConfig
    from trailblaze.sim.world import clearance_kernels

    arena = build_arena(SPEC, np.random.default_rng(0))
    seen = {}
    for kernels in (True, False):
        monkeypatch.setattr(clearance_kernels, "ENABLED", kernels)
        model, data, info = build_world(arena, "legged", (4.4, 2.8), 0.0)
        mon = CollisionMonitor(model, info.obstacles, trunk_body=model.body(C.TRUNK_BODY).id)
        walker = Walker(model, data, "legged", WalkerConfig())
        trace: list = []

        def step(mon=mon, data=data, trace=trace) -> None:
            mon.update(data)
            trace.append(mon.min_clearance)

        walker.walk_to([(6.8, 2.8)], timeout_s=8.0, on_control_step=step)
        seen[kernels] = trace
    assert len(seen[True]) > 100 and seen[True] == seen[False]
    assert 0 < min(c for c in seen[True] if c is not None) < 0.5


def test_culling_far_obstacles_changes_no_physics_and_no_event() -> None:
    """``cull_far``: a legged walk through a row of cylinders, brushing one (the walk ends
    pressed against it), gives bit-identical states at every control step, the same events
    and clearance as with every obstacle in collision detection; far ones really are out."""
    from trailblaze.sim.go1.walker import Walker, WalkerConfig

    spec = ArenaSpec(size_m=(10.0, 6.0), obstacles=Obstacles(explicit=tuple(
        ExplicitObstacle(shape="cylinder", center_m=(2.0 + 1.5 * i, 3.0 + (0.55 if i % 2 else
                                                                         -0.55)), radius_m=0.2)
        for i in range(5)) + (ExplicitObstacle(shape="cylinder", center_m=(8.6, 3.0),
                                               radius_m=0.3),)))
    arena = build_arena(spec, np.random.default_rng(0))
    seen = {}
    for cull in (False, True):
        model, data, info = build_world(arena, "legged", (1.0, 3.0), 0.0)
        mon = CollisionMonitor(model, info.obstacles, trunk_body=model.body(C.TRUNK_BODY).id,
                               cull_far=cull)
        walker = Walker(model, data, "legged", WalkerConfig())
        walker.physics_hooks.append(mon)
        walker.reset_controller()
        states: list = []
        active: list = []

        def step(mon=mon, data=data, model=model, states=states, active=active) -> None:
            mon.update(data)
            states.append(np.concatenate([data.qpos, data.qvel]))
            active.append(int((model.geom_contype[mon._obstacles] != 0).sum()))

        walker.walk_to([(9.0, 3.0)], timeout_s=25.0, on_control_step=step)
        events = [(e.time, e.obstacle, e.bodies, e.peak_penetration_m) for e in mon.events]
        seen[cull] = (np.array(states), events, mon.min_clearance, active)
        mon.restore_collisions()
        assert (model.geom_contype[mon._obstacles] != 0).all()
    plain, culled = seen[False], seen[True]
    assert plain[0].shape == culled[0].shape and np.array_equal(plain[0], culled[0])
    assert plain[1] == culled[1] and len(plain[1]) >= 1  # the last cylinder is touched
    assert plain[2] == culled[2] < 0
    n_obs = len(info.obstacles)
    assert max(plain[3]) == n_obs and min(culled[3]) < max(culled[3]) < n_obs
