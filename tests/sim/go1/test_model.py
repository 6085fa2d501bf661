"""Tests of the Go1-like MJCF model, the collision-bit scheme and the robot spec helpers."""

from __future__ import annotations

import math
import warnings

import mujoco
import numpy as np
import pytest

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.model import (
    attach_robot,
    flat_world_spec,
    place_robot,
    robot_spec,
    trunk_pose,
)
from trailblaze.sim.go1.walker import FALL_MAX_TILT_RAD, FALL_MIN_TRUNK_HEIGHT_M, Walker


def _compile(spec: mujoco.MjSpec) -> mujoco.MjModel:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MuJoCo warns about an empty attach prefix
        return spec.compile()


@pytest.fixture(scope="module")
def scene() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(C.SCENE_FLAT_XML))


def test_actuators_and_torque_limits(scene: mujoco.MjModel) -> None:
    assert scene.nu == 12
    for i, (act, joint) in enumerate(zip(C.ACTUATOR_NAMES, C.JOINT_NAMES, strict=True)):
        a = scene.actuator(act)
        assert a.id == i
        assert scene.joint(a.trnid[0]).name == joint
        limit = C.TORQUE_LIMITS[C.JOINT_KINDS[i % 3]]
        assert a.forcelimited[0] == 1
        np.testing.assert_allclose(a.forcerange, [-limit, limit])
    np.testing.assert_allclose(scene.joint("FL_hip_joint").range, [-0.863, 0.863])
    np.testing.assert_allclose(scene.joint("RR_thigh_joint").range, [-0.686, 4.501])
    np.testing.assert_allclose(scene.joint("FR_calf_joint").range, [-2.818, -0.888])


def test_mass_geometry_and_sites(scene: mujoco.MjModel) -> None:
    trunk = scene.body(C.TRUNK_BODY).id
    assert 11.5 < scene.body_subtreemass[trunk] < 12.5
    assert scene.body_mass[trunk] == pytest.approx(5.204)
    np.testing.assert_allclose(scene.geom("trunk_box").size, [0.1881, 0.04675, 0.057])
    np.testing.assert_allclose(scene.body("FL_hip").pos, [0.1881, 0.04675, 0.0])
    np.testing.assert_allclose(scene.body("RR_thigh").pos, [0.0, -0.08, 0.0])
    np.testing.assert_allclose(scene.body("RL_calf").pos, [0.0, 0.0, -0.213])
    for foot in C.FOOT_GEOMS:
        assert scene.geom(foot).size[0] == pytest.approx(C.FOOT_RADIUS)
    lidar = scene.site(C.LIDAR_SITE)
    assert lidar.bodyid[0] == trunk
    assert lidar.pos[2] == pytest.approx(0.1)
    for name in (C.SENSOR_QUAT, C.SENSOR_GYRO, C.SENSOR_ACC, C.SENSOR_VEL):
        assert scene.sensor(name).objid[0] == scene.site(C.IMU_SITE).id


def test_geom_groups_and_collision_bits(scene: mujoco.MjModel) -> None:
    floor = scene.geom("floor").id
    robot_geoms = [g for g in range(scene.ngeom) if scene.geom_bodyid[g] != 0]
    assert len(robot_geoms) == 1 + 4 * 4
    for g in robot_geoms:
        assert scene.geom_group[g] == C.ROBOT_GEOM_GROUP
        name = scene.geom(g).name
        assert scene.geom_contype[g] == C.ROBOT_CONTYPE
        expected = C.FOOT_CONAFFINITY if name in C.FOOT_GEOMS else C.ROBOT_CONAFFINITY
        assert scene.geom_conaffinity[g] == expected
    assert scene.geom_contype[floor] == C.FLOOR_CONTYPE
    assert scene.geom_conaffinity[floor] == C.FLOOR_CONAFFINITY


def _contact_pairs(model: mujoco.MjModel, data: mujoco.MjData) -> set[tuple[str, str]]:
    names = set()
    for c in data.contact[: data.ncon]:
        a, b = model.geom(c.geom1).name, model.geom(c.geom2).name
        names.add((min(a, b), max(a, b)))
    return names


def test_floor_touches_only_feet_and_obstacles_touch_everything() -> None:
    world = mujoco.MjSpec()
    world.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0, 0, 0.05],
        contype=C.FLOOR_CONTYPE,
        conaffinity=C.FLOOR_CONAFFINITY,
    )
    # A wall slab through the whole robot footprint, just above the floor.
    world.worldbody.add_geom(
        name="wall",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[1.0, 1.0, 0.02],
        pos=[0, 0, 0.6],
        contype=C.OBSTACLE_CONTYPE,
        conaffinity=C.OBSTACLE_CONAFFINITY,
    )
    attach_robot(world, "legged", 0.0, 0.0, 0.0, prefix="r/")
    model = _compile(world)
    data = mujoco.MjData(model)
    place_robot(model, data, 0.0, 0.0, 0.0, prefix="r/")
    # Sink the robot so every geom penetrates the floor: only feet may touch it.
    data.qpos[2] = 0.0
    mujoco.mj_forward(model, data)
    pairs = _contact_pairs(model, data)
    assert {("floor", f"r/{f}") for f in C.FOOT_GEOMS} <= pairs
    assert all(p[0] != "floor" or p[1] in {f"r/{f}" for f in C.FOOT_GEOMS} for p in pairs)
    assert all("wall" not in p for p in pairs)  # no robot<->robot pairs either:
    assert all(p[0] in ("floor", "wall") or p[1] in ("floor", "wall") for p in pairs)
    # Lift it into the wall slab: trunk, hips, thighs, calves and feet all hit the wall.
    for z in (0.6, 0.6 + 0.12, 0.6 + 0.28):
        data.qpos[2] = z
        mujoco.mj_forward(model, data)
        pairs |= _contact_pairs(model, data)
    hit = {p[0] if p[1] == "wall" else p[1] for p in pairs if "wall" in p}
    for leg in C.LEG_NAMES:
        assert {
            f"r/{leg}_hip_geom",
            f"r/{leg}_thigh_geom",
            f"r/{leg}_calf_geom",
            f"r/{leg}_foot",
        } <= hit
    assert "r/trunk_box" in hit


@pytest.mark.parametrize("mode", ["legged", "planar"])
@pytest.mark.parametrize("prefix", ["", "go1/"])
def test_attach_and_place(mode: str, prefix: str) -> None:
    model = _compile(flat_world_spec(mode, prefix))  # type: ignore[arg-type]
    data = mujoco.MjData(model)
    place_robot(model, data, 1.5, -2.0, 0.7, prefix)
    x, y, z, yaw = trunk_pose(model, data, prefix)
    assert (x, y, yaw) == pytest.approx((1.5, -2.0, 0.7), abs=1e-9)
    assert z == pytest.approx(C.HOME_TRUNK_HEIGHT)
    nu = 12 if mode == "legged" else 3
    assert model.nu == nu
    assert model.nq == (19 if mode == "legged" else 3)
    assert data.site(prefix + C.LIDAR_SITE).xpos[2] == pytest.approx(z + 0.1)


def test_planar_spec_keeps_footprint() -> None:
    legged = mujoco.MjModel.from_xml_path(str(C.GO1_XML))
    ld = mujoco.MjData(legged)
    mujoco.mj_resetDataKeyframe(legged, ld, legged.key(C.HOME_KEY).id)
    mujoco.mj_forward(legged, ld)
    planar = robot_spec("planar").compile()
    pd = mujoco.MjData(planar)
    mujoco.mj_forward(planar, pd)
    for site in C.FEET_SITES:
        np.testing.assert_allclose(pd.site(site).xpos, ld.site(site).xpos, atol=1e-9)
    assert planar.ngeom == legged.ngeom
    assert planar.nkey == 0


def test_home_keyframe_foot_height(scene: mujoco.MjModel) -> None:
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, scene.key(C.HOME_KEY).id)
    mujoco.mj_forward(scene, data)
    assert 0.27 <= data.qpos[2] <= 0.30
    for site in C.FEET_SITES:
        assert data.site(site).xpos[2] == pytest.approx(C.FOOT_RADIUS, abs=2e-3)


def test_stands_five_seconds_under_pd_hold() -> None:
    model = _compile(flat_world_spec("legged"))
    data = mujoco.MjData(model)
    place_robot(model, data, 0.0, 0.0, 0.0)
    walker = Walker(model, data, "legged")
    heights, tilts = [], []

    def record() -> None:
        heights.append(float(data.xpos[walker.trunk_id, 2]))
        tilts.append(math.acos(min(1.0, float(data.xmat[walker.trunk_id, 8]))))

    assert walker.stand(5.0, on_control_step=record) == "ok"
    assert data.time == pytest.approx(5.0, abs=0.05)
    assert min(heights) > FALL_MIN_TRUNK_HEIGHT_M
    assert 0.26 < min(heights) and max(heights) < 0.30
    assert max(tilts) < min(0.1, FALL_MAX_TILT_RAD)
    x, y, _, _ = trunk_pose(model, data)
    assert math.hypot(x, y) < 0.03
