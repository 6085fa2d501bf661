"""Any 12-joint quadruped MJCF: a model the test writes (not the shipped Go1: other names,
mass, link lengths, hip offsets, motor actuators, a missing visual mesh) is described from its
own geometry, walks with both stacks and explores lab_6x5; bad files exit 2 naming the field."""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from trailblaze.resources import SCENARIOS_DIR
from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.custom import LegMap, RobotSource, robot_spec_from_file
from trailblaze.sim.go1.description import GO1
from trailblaze.sim.go1.model import attach_robot, place_robot, robot_spec_described
from trailblaze.sim.go1.stack import make_walker
from trailblaze.sim.scenario.loading import load_scenario, override

sys.path.insert(0, str(Path(__file__).parent))
from quadruped_xml import LEG_MAP, write_quadruped  # noqa: E402

FOOTPRINT = [0.47, 0.23]
"""Half extents of the generated robot's body box: the Go1's plus its 22 mm longer hips."""


def _source(path: Path) -> RobotSource:
    return RobotSource(path, {k: LegMap(tuple(v["joints"]), v["foot"])  # type: ignore[arg-type]
                              for k, v in LEG_MAP.items()})


def test_the_description_comes_from_the_file(tmp_path: Path) -> None:
    spec, d = robot_spec_from_file(_source(write_quadruped(tmp_path)))
    assert (d.thigh_length, d.calf_length, d.foot_radius) == pytest.approx((0.24, 0.25, 0.022))
    np.testing.assert_allclose(d.hip_array, [[0.21, -0.055, 0], [0.21, 0.055, 0],
                                             [-0.21, -0.055, 0], [-0.21, 0.055, 0]], atol=1e-12)
    np.testing.assert_allclose(d.l1, [-0.09, 0.09, -0.09, 0.09], atol=1e-12)
    assert d.torque_limits == (28.0, 28.0, 42.0) * 4  # the motors' ctrlrange x gear
    assert d.mass == pytest.approx(6.5 + 4 * (0.75 + 1.1 + 0.24))
    # The home pose stands the foot straight below the hip at the stated height fraction.
    foot_z = -(0.24 * np.cos(d.home_joint_angles[1])
               + 0.25 * np.cos(d.home_joint_angles[1] + d.home_joint_angles[2]))
    assert foot_z == pytest.approx(-0.62 * 0.49)
    assert d.home_trunk_height == pytest.approx(0.62 * 0.49 + 0.022, abs=1e-4)
    model = spec.compile()
    # The harness's names, its own 12 PD actuators (the motors gone), the IMU sensors; the
    # visual mesh whose file is absent dropped, the rest in the robot geom group.
    assert [model.actuator(i).name for i in range(model.nu)] == list(C.ACTUATOR_NAMES)
    assert model.actuator_biastype[0] == mujoco.mjtBias.mjBIAS_AFFINE
    assert model.actuator_forcerange[2].tolist() == [-42.0, 42.0]
    for name in (*C.JOINT_NAMES, C.ROOT_JOINT):
        model.joint(name)
    for name in (C.SENSOR_QUAT, C.SENSOR_GYRO, C.SENSOR_ACC, C.SENSOR_VEL):
        model.sensor(name)
    assert model.nmesh == 0 and model.body(C.TRUNK_BODY).name == "trunk"
    assert set(model.geom_group.tolist()) == {C.ROBOT_GEOM_GROUP}
    feet = [model.geom(n).id for n in C.FOOT_GEOMS]
    assert set(model.geom_conaffinity[feet].tolist()) == {C.FOOT_CONAFFINITY}


def test_menagerie_names_need_no_mapping(tmp_path: Path) -> None:
    """Joints named as Menagerie's, feet unnamed (its A1), position servos: found unaided."""
    spec, d = robot_spec_from_file(RobotSource(write_quadruped(tmp_path, menagerie_names=True)))
    assert (d.thigh_length, d.calf_length, d.foot_radius) == pytest.approx((0.24, 0.25, 0.022))
    assert d.torque_limits == (28.0, 28.0, 42.0) * 4  # the servos' forcerange
    model = spec.compile()
    for name in C.FOOT_GEOMS:
        assert model.geom_size[model.geom(name).id, 0] == pytest.approx(0.022)


def test_the_go1_file_read_as_any_model_gives_the_go1_figures() -> None:
    """go1.xml has Menagerie's names: read through the same path, its figures are GO1's."""
    _, d = robot_spec_from_file(RobotSource(C.GO1_XML))
    np.testing.assert_allclose(d.hip_array, GO1.hip_array, atol=1e-12)
    np.testing.assert_allclose(d.l1, GO1.l1, atol=1e-12)
    assert (d.thigh_length, d.calf_length, d.foot_radius) == pytest.approx(
        (GO1.thigh_length, GO1.calf_length, GO1.foot_radius), abs=1e-12)
    assert d.torque_limits == GO1.torque_limits
    np.testing.assert_allclose(d.home_joint_angles, GO1.home_joint_angles, atol=0.03)
    assert d.home_trunk_height == pytest.approx(GO1.home_trunk_height, abs=0.002)
    assert robot_spec_described()[1] is GO1  # the shipped robot keeps its own figures


@pytest.mark.parametrize("controller", ["raibert", "mpc"])
def test_the_generated_robot_walks_a_square(tmp_path: Path, controller: str) -> None:
    world = mujoco.MjSpec()
    world.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                             contype=C.FLOOR_CONTYPE, conaffinity=C.FLOOR_CONAFFINITY,
                             friction=[1.0, 0.02, 0.01])
    robot = attach_robot(world, "legged", 0.0, 0.0, 0.0, "r/",
                         source=_source(write_quadruped(tmp_path)))
    model = world.compile()
    data = mujoco.MjData(model)
    place_robot(model, data, 0.0, 0.0, 0.0, "r/", robot=robot)
    walker = make_walker(model, data, "legged", controller, "r/", robot=robot)
    walker.reset_controller()
    assert walker.stand(0.4) == "ok"
    for target in ([1.2, 0.0], [1.2, 0.8]):  # forward, then sideways (heading held)
        res = walker.walk_to([target], 12.0)
        assert res.status == "arrived", res.reason
        assert res.elapsed_s < 0.6 + np.hypot(1.2, 0.8) / 0.3
    assert walker.fall_reason() is None


def _scenario(tmp_path: Path, **robot: object) -> Path:
    write_quadruped(tmp_path)
    text = yaml.safe_load((SCENARIOS_DIR / "lab_6x5.yaml").read_text())
    text["robot"].update({"model": "quadruped.xml", "legs": LEG_MAP,
                          "lidar_mount": {"body": "torso", "offset": [0.05, 0.0, 0.1]},
                          "footprint_m": FOOTPRINT, **robot})
    path = tmp_path / "lab.yaml"
    path.write_text(yaml.safe_dump(text), encoding="utf-8")
    return path


def test_a_bad_model_file_exits_2_naming_the_field(tmp_path: Path, capsys) -> None:
    bad_leg = dict(LEG_MAP, FR={"joints": ["rf_haa", "rf_hip", "rf_kfe"], "foot": "rf_sole"})
    path = _scenario(tmp_path, legs=bad_leg)
    quiet = ["--quiet", "--rrd", str(tmp_path / "r.rrd"), "--summary", str(tmp_path / "s.json")]
    assert main(["run", str(path), *quiet]) == 2
    assert "robot.legs.FR.joints: no joint 'rf_hip' (hip)" in capsys.readouterr().err
    (tmp_path / "eleven.xml").write_text(
        (tmp_path / "quadruped.xml").read_text().replace(
            '<joint name="lh_haa" axis="1 0 0" range="-0.8 0.8" damping="1" armature="0.01"/>',
            ""), encoding="utf-8")
    path = _scenario(tmp_path, model="eleven.xml")
    assert main(["run", str(path), *quiet]) == 2
    assert "robot.model: needs 12 hinge joints" in capsys.readouterr().err
    assert main(["run", str(_scenario(tmp_path, model="absent.xml")), *quiet]) == 2
    assert "robot.model: no such MJCF file" in capsys.readouterr().err
    go1 = tmp_path / "go1.yaml"
    go1.write_text("name: x\nrobot: {lidar_mount: {body: trunk}}\n", encoding="utf-8")
    assert main(["run", str(go1), *quiet]) == 2
    assert "lidar_mount: only with a robot.model file" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["raibert", "mpc"])
def test_the_generated_robot_explores_lab_6x5(tmp_path: Path, controller: str) -> None:
    """Both stacks: no fall, no collision, the target coverage (an unseen seed, 100)."""
    path = _scenario(tmp_path)
    s = override(load_scenario(path), {"robot.controller": controller, "seed": 100})
    summary = run_scenario(s, scenario_path=path, handle_signals=False).summary
    assert summary["status"] == "target_reached", summary["reason"]
    assert summary["collisions"] == 0 and summary["fall"] is None
    assert summary["coverage"] >= s.limits.target_coverage
    assert summary["controller"] == controller and summary["robot_model"] == "quadruped.xml"


def test_planar_mode_freezes_the_generated_legs_in_its_home_pose(tmp_path: Path) -> None:
    spec, d = robot_spec_described("planar", source=_source(write_quadruped(tmp_path)))
    model = spec.compile()
    assert model.nu == 3 and model.njnt == 3  # planar_x, planar_y, planar_yaw only
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    feet = [data.geom_xpos[model.geom(n).id] - data.xpos[model.body(C.TRUNK_BODY).id]
            for n in C.FOOT_GEOMS]
    # Each foot straight below its hip, its sole on the floor.
    assert data.xpos[model.body(C.TRUNK_BODY).id][2] == pytest.approx(d.home_trunk_height)
    for foot, hip in zip(feet, d.hip_array, strict=True):
        assert foot[0] == pytest.approx(hip[0], abs=1e-6)
        assert foot[2] == pytest.approx(-(d.home_trunk_height - d.foot_radius), abs=1e-3)
