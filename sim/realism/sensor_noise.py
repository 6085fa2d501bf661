"""Control realism of a legged run (``robot.control``): IMU and joint-encoder noise on what the
controller reads, and the Go1's motor model (torque-speed line, no-load joint speeds).

Every field is off by default. The noise comes from the run's realism stream
(``RunStreams.get("control")``), drawn in a fixed order (gyro, tilt, body velocity, encoders; each
only when set), so the same scenario and seed give the same run.

* IMU: the trot controller reads the trunk's attitude (framequat), gyro and body velocity;
  each reading gets white noise (the attitude as a random roll / pitch rotation in the trunk
  frame). The pose estimate (``robot.localization``) has its own sensor noise.
* Encoders: the joint positions the controller reads, and the joint-space PD inside MuJoCo's
  actuators (a Go1 runs its PD on the motor board from the same encoders), see noisy joint
  positions and velocities, a fresh draw every physics step. The PD's noise enters through
  the actuator's constant bias term: ``b0 = b1 n_q + b2 n_v`` makes MuJoCo's affine force
  ``kp (ctrl - (q + n_q)) - kd (qdot + n_v)``.
* Motor model ``torque_speed``: the torque a motor can give in the direction it turns falls
  linearly from its stall torque (``actuator_forcerange``: 23.7 N m hip / thigh, 35.55 N m
  knee, after ``randomize.motor_strength``) to zero at the no-load speed (the URDF's joint
  velocity limits, ``constants.JOINT_SPEED_LIMITS``: 30.1 / 30.1 / 20.06 rad/s); braking
  torque stays at the stall figure. Set every physics step from the joint velocity.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import mujoco
import numpy as np
from pydantic import Field

from trailblaze.sim.geometry import quat_mul
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.description import GO1, RobotDescription
from trailblaze.sim.world.spec import StrictModel


class Control(StrictModel):
    """What the legged controller reads and what its motors can do (every field off)."""

    imu_noise_std_rad_s: Annotated[float, Field(ge=0, le=1)] = 0.0
    """White noise on each gyro reading the controller uses, per axis, rad/s."""
    imu_tilt_noise_std_rad: Annotated[float, Field(ge=0, le=0.2)] = 0.0
    """White noise on the attitude the controller reads: a roll and a pitch error, rad."""
    velocity_noise_std_mps: Annotated[float, Field(ge=0, le=1)] = 0.0
    """White noise on each body-velocity reading of the trot controller, per axis, m/s."""
    encoder_noise_std_rad: Annotated[float, Field(ge=0, le=0.1)] = 0.0
    """White noise on every joint-position reading (controller and motor PD), rad."""
    encoder_velocity_noise_std_rad_s: Annotated[float, Field(ge=0, le=10)] = 0.0
    """White noise on every joint-velocity reading of the motor PD (its damping), rad/s."""
    motor_model: Literal["ideal", "torque_speed"] = "ideal"
    """ideal: the full torque limit at any speed; torque_speed: the available torque falls
    linearly from the stall torque to zero at the Go1's no-load joint speed."""

    @property
    def active(self) -> bool:
        return self != Control()


def tilt_quat(roll: float, pitch: float) -> np.ndarray:
    """The rotation by the vector (roll, pitch, 0), trunk frame, as a (w, x, y, z) quaternion."""
    a = math.hypot(roll, pitch)
    if a == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    s = math.sin(a / 2) / a
    return np.array([math.cos(a / 2), roll * s, pitch * s, 0.0])


class ControlRealism:
    """The walker's ``sensor_noise`` reader and, with encoder noise or the motor model, a
    physics hook (every step) that sets the motor PD's noise and torque limits."""

    def __init__(self, cfg: Control, model: mujoco.MjModel, data: mujoco.MjData,
                 rng: np.random.Generator, prefix: str, robot: RobotDescription = GO1) -> None:
        self.cfg, self.model, self.rng = cfg, model, rng
        joints = [model.joint(prefix + n) for n in C.JOINT_NAMES]
        self.qadr = np.array([j.qposadr[0] for j in joints])
        self.dadr = np.array([j.dofadr[0] for j in joints])
        self.act = np.array([model.actuator(prefix + n).id for n in C.ACTUATOR_NAMES])
        self.s_quat, self.s_gyro, self.s_vel = (
            int(model.sensor(prefix + n).adr[0])
            for n in (C.SENSOR_QUAT, C.SENSOR_GYRO, C.SENSOR_VEL))
        self.stall = model.actuator_forcerange[self.act, 1].copy()
        self.b0 = model.actuator_biasprm[self.act, 0].copy()  # encoder offsets (randomize)
        kinds = [C.JOINT_KINDS[k % 3] for k in range(len(C.JOINT_NAMES))]
        self.kinds = kinds
        self.w0 = np.array(robot.joint_speed_limits)  # the Go1's: C.JOINT_SPEED_LIMITS
        self.torque_speed = cfg.motor_model == "torque_speed"
        self.pd_noise = cfg.encoder_noise_std_rad > 0 or cfg.encoder_velocity_noise_std_rad_s > 0
        self.wants_every_step = self.torque_speed or self.pd_noise
        self.steps = 0
        self.limited = 0
        self.max_speed = np.zeros(len(self.act))
        self._prepare(data)

    def __call__(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """(sensordata, qpos) as the controller reads them: copies with the noise added."""
        c, rng = self.cfg, self.rng
        sd = data.sensordata.copy()
        qpos = data.qpos.copy()
        if c.imu_noise_std_rad_s > 0:
            sd[self.s_gyro:self.s_gyro + 3] += rng.normal(0.0, c.imu_noise_std_rad_s, 3)
        if c.imu_tilt_noise_std_rad > 0:
            r, p = rng.normal(0.0, c.imu_tilt_noise_std_rad, 2)
            q = sd[self.s_quat:self.s_quat + 4]
            sd[self.s_quat:self.s_quat + 4] = quat_mul(q, tilt_quat(float(r), float(p)))
        if c.velocity_noise_std_mps > 0:
            sd[self.s_vel:self.s_vel + 3] += rng.normal(0.0, c.velocity_noise_std_mps, 3)
        if c.encoder_noise_std_rad > 0:
            qpos[self.qadr] += rng.normal(0.0, c.encoder_noise_std_rad, len(self.qadr))
        return sd, qpos

    def limits(self, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) torque of each motor at joint speeds ``qdot``: the torque-speed line in the
        direction of motion, the stall torque against it."""
        line = self.stall * np.clip(1.0 - np.abs(qdot) / self.w0, 0.0, 1.0)
        return np.where(qdot < 0, -line, -self.stall), np.where(qdot > 0, line, self.stall)

    def _prepare(self, data: mujoco.MjData) -> None:
        """Noise and torque limits for the next physics step (from the state now)."""
        m, a = self.model, self.act
        if self.pd_noise:
            c, n = self.cfg, len(a)
            nq = (self.rng.normal(0.0, c.encoder_noise_std_rad, n)
                  if c.encoder_noise_std_rad > 0 else 0.0)
            nv = (self.rng.normal(0.0, c.encoder_velocity_noise_std_rad_s, n)
                  if c.encoder_velocity_noise_std_rad_s > 0 else 0.0)
            m.actuator_biasprm[a, 0] = (self.b0 + m.actuator_biasprm[a, 1] * nq
                                        + m.actuator_biasprm[a, 2] * nv)
        if self.torque_speed:
            lo, hi = self.limits(data.qvel[self.dadr])
            m.actuator_forcerange[a, 0] = lo
            m.actuator_forcerange[a, 1] = hi

    def after_physics_step(self, data: mujoco.MjData) -> None:
        if self.torque_speed:  # the step just taken used the limits set before it
            f = data.actuator_force[self.act]
            lo, hi = self.model.actuator_forcerange[self.act].T
            cut = ((f >= hi - 1e-9) & (hi < self.stall - 1e-9)) | (
                (f <= lo + 1e-9) & (lo > -self.stall + 1e-9))
            self.limited += int(np.count_nonzero(cut))
        self.steps += 1
        np.maximum(self.max_speed, np.abs(data.qvel[self.dadr]), out=self.max_speed)
        self._prepare(data)

    def report(self) -> dict[str, Any]:
        """Summary figures: the physics steps watched, the highest joint speed per joint kind
        [rad/s] and the share of motor-steps the torque-speed line cut (with that model)."""
        if not self.wants_every_step:
            return {}
        out: dict[str, Any] = {"physics_steps": self.steps, "max_joint_speed_rad_s": {
            k: round(float(max(v for v, kk in zip(self.max_speed, self.kinds, strict=True)
                               if kk == k)), 4) for k in C.JOINT_KINDS}}
        if self.torque_speed:
            out["torque_limited_share"] = round(
                self.limited / max(1, self.steps * len(self.act)), 6)
        return out
