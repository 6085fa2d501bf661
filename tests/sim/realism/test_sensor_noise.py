"""Control realism measured against its setting: IMU and encoder noise, the motor PD's noise,
the torque-speed line and the Go1's joint speed limits (real MuJoCo, the real walker)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import build_setting, make_robot
from trailblaze.sim.episode.summary import RunState
from trailblaze.sim.geometry import quat_mul as _quat_mul
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.walker import Walker
from trailblaze.sim.realism.sensor_noise import Control, ControlRealism
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.spec import ArenaSpec


def _legged(cfg: Control, seed: int = 0) -> tuple[mujoco.MjModel, mujoco.MjData, Walker,
                                                  ControlRealism]:
    arena = build_arena(ArenaSpec(size_m=(8.0, 8.0)), np.random.default_rng(0))
    model, data, info = build_world(arena, "legged", (3.5, 3.5), 0.0)
    walker = Walker(model, data, "legged", prefix=info.prefix)
    ctl = ControlRealism(cfg, model, data, np.random.default_rng(seed), info.prefix)
    walker.sensor_noise = ctl
    walker.physics_hooks.append(ctl)
    walker.reset_controller()
    return model, data, walker, ctl


class Recorder:
    """A physics hook keeping what each step used: actuator force, length, velocity, ctrl."""

    wants_every_step = True

    def __init__(self, act: np.ndarray) -> None:
        self.act, self.rows = act, []

    def after_physics_step(self, data: mujoco.MjData) -> None:
        a = self.act
        self.rows.append(np.stack([data.actuator_force[a], data.actuator_length[a],
                                   data.actuator_velocity[a], data.ctrl[a]]))

    def array(self) -> np.ndarray:
        return np.array(self.rows)  # (steps, 4, 12)


def test_imu_and_encoder_noise_std_match_the_setting() -> None:
    cfg = Control(imu_noise_std_rad_s=0.02, imu_tilt_noise_std_rad=0.01,
                  velocity_noise_std_mps=0.03, encoder_noise_std_rad=0.004)
    model, data, _, ctl = _legged(cfg)
    mujoco.mj_forward(model, data)
    sd0, q0 = data.sensordata.copy(), data.qpos.copy()
    reads = [ctl(data) for _ in range(3000)]
    sd = np.array([r[0] for r in reads])
    gyro = sd[:, ctl.s_gyro:ctl.s_gyro + 3] - sd0[ctl.s_gyro:ctl.s_gyro + 3]
    vel = sd[:, ctl.s_vel:ctl.s_vel + 3] - sd0[ctl.s_vel:ctl.s_vel + 3]
    enc = np.array([r[1][ctl.qadr] for r in reads]) - q0[ctl.qadr]
    true_q = sd0[ctl.s_quat:ctl.s_quat + 4] * np.array([1, -1, -1, -1])  # its inverse
    rel = np.array([_quat_mul(true_q, r[ctl.s_quat:ctl.s_quat + 4]) for r in sd])
    tilt = 2 * rel[:, 1:3] * np.sign(rel[:, :1])  # small rotation vector: roll, pitch
    np.testing.assert_allclose(gyro.std(axis=0), 0.02, rtol=0.06)
    np.testing.assert_allclose(vel.std(axis=0), 0.03, rtol=0.06)
    np.testing.assert_allclose(tilt.std(axis=0), 0.01, rtol=0.06)
    np.testing.assert_allclose(enc.std(axis=0), 0.004, rtol=0.1)
    assert np.abs(rel[:, 3]).max() < 1e-12  # no yaw error: only roll and pitch
    assert (data.sensordata == sd0).all() and (data.qpos == q0).all()  # truth untouched


def test_the_motor_pd_sees_the_encoder_noise() -> None:
    sq, sv = 0.003, 0.2
    model, data, walker, ctl = _legged(Control(encoder_noise_std_rad=sq,
                                               encoder_velocity_noise_std_rad_s=sv))
    rec = Recorder(ctl.act)
    walker.physics_hooks.append(rec)
    assert walker.stand(2.0) == "ok"
    f, q, v, u = np.moveaxis(rec.array(), 1, 0)
    kp, kd = walker.cfg.kp, walker.cfg.kd
    residual = f - (kp * (u - q) - kd * v)  # the PD's force on noisy readings minus on true
    assert np.abs(f).max() < min(C.TORQUE_LIMITS.values())  # no clamp hides the noise
    want = math.hypot(kp * sq, kd * sv)
    np.testing.assert_allclose(residual.std(), want, rtol=0.05)
    assert abs(residual.mean()) < 0.05 * want


def test_torque_never_above_the_torque_speed_line_over_a_walk() -> None:
    model, data, walker, ctl = _legged(Control(motor_model="torque_speed"))
    rec = Recorder(ctl.act)
    walker.physics_hooks.append(rec)
    assert walker.stand(0.5) == "ok"
    res = walker.walk_to([(4.5, 3.5), (4.5, 4.5)], 15.0)
    assert res.status == "arrived", res
    f, _, v, _ = np.moveaxis(rec.array(), 1, 0)
    line = ctl.stall * np.clip(1 - np.abs(v) / ctl.w0, 0, 1)
    assert (f * np.sign(v) <= line + 1e-6).all()  # motoring torque under the line
    assert (np.abs(f) <= ctl.stall + 1e-6).all()
    assert (np.abs(v) < ctl.w0).all()  # joint speeds within the Go1's limits
    assert np.abs(v).max() > 0.2 * ctl.w0.min()  # and the legs did move
    rep = ctl.report()
    assert rep["physics_steps"] == len(f)
    assert set(rep["max_joint_speed_rad_s"]) == set(C.JOINT_KINDS)


@pytest.mark.parametrize("motor", ["ideal", "torque_speed"])
def test_a_free_calf_swing_stops_at_the_no_load_speed(motor: str) -> None:
    model, data, walker, ctl = _legged(Control(motor_model=motor))
    model.opt.gravity[:] = 0.0  # floating: only the motor drives the calf
    data.qpos[walker.root_q + 2] = 1.5
    mujoco.mj_forward(model, data)
    k = 2  # FR calf: from its home angle to the far end of its range, in one PD step
    model.actuator_biasprm[ctl.act[k], 2] = 0.0  # no PD damping: the motor alone limits it
    model.dof_damping[ctl.dadr[k]] = 0.0  # nor the joint's (Menagerie's 2 N m s/rad caps it)
    data.ctrl[ctl.act] = data.qpos[ctl.qadr]
    data.ctrl[ctl.act[k]] = walker.qhi[k]
    speeds = []
    for _ in range(60):
        mujoco.mj_step(model, data)
        ctl.after_physics_step(data)
        speeds.append(abs(float(data.qvel[ctl.dadr[k]])))
    limit = C.JOINT_SPEED_LIMITS["calf"]
    if motor == "ideal":
        assert max(speeds) > limit  # the ideal motor overshoots the Go1's knee speed
    else:
        assert max(speeds) <= limit + 1e-6
        assert ctl.report()["torque_limited_share"] > 0  # the line did the limiting


def test_control_noise_repeats_per_seed_and_changes_the_walk() -> None:
    def walk(cfg: Control, seed: int) -> tuple[float, ...]:
        model, data, walker, _ = _legged(cfg, seed)
        walker.stand(0.3)
        walker.walk_to([(4.0, 3.5)], 6.0)
        return tuple(data.qpos[:7].tolist())

    noisy = Control(imu_noise_std_rad_s=0.02, imu_tilt_noise_std_rad=0.01,
                    encoder_noise_std_rad=0.002)
    assert walk(noisy, 1) == walk(noisy, 1)
    assert walk(noisy, 1) != walk(noisy, 2)
    assert walk(noisy, 1) != walk(Control(), 1)


def test_off_by_default_leaves_the_walker_as_it_was(quick_scenario) -> None:
    s = quick_scenario("frontier", "legged", 0, 1)
    assert not s.robot.control.active
    arena, start, _ = build_setting(s)
    st = RunState(s, arena, start)
    robot = make_robot(st, None, None)
    assert st.control is None and robot.walker.sensor_noise is None
    s2 = quick_scenario("frontier", "legged", 0, 1, robot__control__motor_model="torque_speed")
    st2 = RunState(s2, arena, start)
    robot2 = make_robot(st2, None, None)
    assert robot2.walker.sensor_noise is st2.control and st2.control in robot2.walker.physics_hooks


@pytest.mark.parametrize("field,value", [("encoder_noise_std_rad", "-0.1"),
                                         ("imu_noise_std_rad_s", "-1"),
                                         ("motor_model", "dc")])
def test_a_bad_control_value_exits_2_naming_the_field(tmp_path, one_line, field: str,
                                                      value: str) -> None:
    code = main(["run", "quick", "--rrd", str(tmp_path / "r.rrd"),
                 "--set", f"robot.control.{field}={value}"])
    assert code == 2
    one_line(f"robot.control.{field}")
