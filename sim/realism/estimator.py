"""The robot's own pose estimate (ground truth, noisy, odometry) and the sensing delay line.

``PoseEstimator.update`` runs once per control step (``RobotPlatform.on_step``):

* ``ground_truth``: the trunk's simulated pose.
* ``noisy``: the true pose plus a bias that random-walks with the distance walked
  (``drift_m_per_m`` std per square-root metre, per axis) plus white Gaussian noise on every
  read. The walk takes one step per ``DRIFT_KNOT_M`` walked and the bias moves linearly from
  one knot to the next, so it drifts smoothly, as an estimator's error does (a fresh step every
  control step would make the estimate jitter at the control rate).
* ``leg_odometry``: yaw as ``odometry``; x, y from the legs: each stance foot (in the gait's
  stance, ``stance``, and touching, as a foot contact sensor says) stays put on the ground,
  so the trunk moved by minus the change of ``R p_i``: p_i the foot's position from forward
  kinematics of the joint encoders (``encoder_noise_std_rad`` white noise), R the IMU's
  roll / pitch under the ESTIMATED yaw; corrected for the foot sphere's rolling (its centre
  moves by radius x the calf's turn); averaged over the feet in stance at both control
  steps. A sliding foot and encoder noise enter, as on the robot (no velocimeter). At the
  trot's switch of diagonal pairs no foot may have stood at both steps; the last velocity is
  then held (dropping those steps lost ~12 % of every distance walked: one control step in
  the ~8 of each half cycle).
* ``odometry``: dead reckoning from simulated sensors only. Yaw integrates the IMU gyro
  (``imu_gyro``, trunk frame, levelled with the trunk attitude the IMU's framequat gives) plus a
  constant bias and white noise; x, y integrate the trunk velocimeter (``imu_vel``: the body
  velocity a Go1 estimates from leg kinematics and the IMU) with a per-axis scale error and
  white noise, rotated by the ESTIMATED yaw. So it drifts, unboundedly, as a real estimator.

``reframe`` turns a scan taken at the true pose into the scan the robot believes it took: the
beam origin and headings moved to the estimated pose (the sensor measures in its own frame).
``DelayLine`` keeps the last ``latency_s`` of (time, scan, estimate, truth) so that a
decision can use the sensing from ``latency_s`` earlier.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np

from trailblaze.policy.mapping.occupancy import Scan
from trailblaze.sim.geometry import wrap_angle
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1 import ik as leg_ik
from trailblaze.sim.go1.description import GO1, RobotDescription

Pose = tuple[float, float, float]
"""(x [m], y [m], yaw [rad]) in the world frame."""


DRIFT_KNOT_M = 0.25
"""Distance walked between two steps of the ``noisy`` drift's random walk, metres."""


class PoseEstimator:
    """The trunk pose the robot believes (``pose()``) next to the simulator's (``truth()``)."""

    def __init__(self, cfg: Any, model: mujoco.MjModel, data: mujoco.MjData, trunk: int,
                 prefix: str, rng: np.random.Generator, stance: Any = None,
                 robot: RobotDescription = GO1) -> None:
        self.cfg, self.mode, self.data, self.trunk, self.rng = cfg, cfg.mode, data, trunk, rng
        self.encoder_offset: Any = 0.0
        """Per leg joint, added to every encoder reading (``randomize.joint_offset_rad``)."""
        self.robot = robot  # leg kinematics and foot radius of leg_odometry
        self.t = float(data.time)
        self.est = np.array(self.truth(), dtype=float)
        self.bias = np.zeros(2)
        self._knots = np.zeros((2, 2))  # the drift walk's last and next knot
        self._since = -1.0  # metres walked since the last knot; < 0: no knot drawn yet
        self._last_xy = self.est[:2].copy()
        self.gyro_bias = float(rng.normal(0.0, cfg.gyro_bias_std_rad_s))
        self.scale = 1.0 + rng.normal(0.0, cfg.velocity_scale_std, 2)
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, prefix + n)
               for n in (C.SENSOR_GYRO, C.SENSOR_VEL)]
        if self.mode == "odometry" and min(ids) < 0:
            raise ValueError("localization odometry needs the imu_gyro and imu_vel sensors")
        self._gyro, self._vel = (int(model.sensor_adr[i]) if i >= 0 else -1 for i in ids)
        if self.mode == "leg_odometry":
            if stance is None:
                raise ValueError("localization leg_odometry needs the gait's stance (legged)")
            self.stance = stance
            self._qadr = np.array([model.joint(prefix + n).qposadr[0] for n in C.JOINT_NAMES])
            self._l1 = robot.l1_array
            self._feet_prev: np.ndarray | None = None
            self._phi_prev: np.ndarray | None = None
            self._stance_prev = [False] * 4
            self._v_leg = np.zeros(2)  # the last leg velocity, world xy [m/s]
            feet = [model.geom(prefix + g).id for g in C.FOOT_GEOMS]
            self._foot_slot = {g: k for k, g in enumerate(feet)}

    def truth(self) -> Pose:
        """The trunk's simulated pose."""
        d, t = self.data, self.trunk
        m = d.xmat[t]
        return float(d.xpos[t, 0]), float(d.xpos[t, 1]), math.atan2(float(m[3]), float(m[0]))

    def update(self) -> None:
        """Advance the estimate to the current sim time (call once per control step)."""
        dt = float(self.data.time) - self.t
        self.t = float(self.data.time)
        if dt <= 0 or self.mode == "ground_truth":
            return
        cfg, rng, sd = self.cfg, self.rng, self.data.sensordata
        if self.mode == "noisy":
            x, y, _ = self.truth()
            walked = math.hypot(x - self._last_xy[0], y - self._last_xy[1])
            self._last_xy[:] = (x, y)
            if walked > 0 and cfg.drift_m_per_m > 0:
                self._drift(walked)
            return
        rot = np.asarray(self.data.xmat[self.trunk]).reshape(3, 3)  # attitude (IMU framequat)
        wz = float((rot @ sd[self._gyro : self._gyro + 3])[2])
        wz += self.gyro_bias + rng.normal(0.0, cfg.gyro_noise_std_rad_s)
        if self.mode == "leg_odometry":
            self._legs(rot, wz, dt)
            return
        v_body = np.asarray(sd[self._vel : self._vel + 3], dtype=float)
        v_world = rot @ v_body
        c, s = math.cos(self.truth()[2]), math.sin(self.truth()[2])
        v_head = np.array([c * v_world[0] + s * v_world[1], -s * v_world[0] + c * v_world[1]])
        v_head = v_head * self.scale + rng.normal(0.0, cfg.velocity_noise_std_mps, 2)
        yaw = self.est[2] + 0.5 * wz * dt  # midpoint heading of the step
        ce, se = math.cos(yaw), math.sin(yaw)
        self.est[0] += (ce * v_head[0] - se * v_head[1]) * dt
        self.est[1] += (se * v_head[0] + ce * v_head[1]) * dt
        self.est[2] = wrap_angle(self.est[2] + wz * dt)

    def _legs(self, rot: np.ndarray, wz: float, dt: float) -> None:
        """One leg-odometry step (see the module docstring)."""
        cfg = self.cfg
        q = self.data.qpos[self._qadr] + self.rng.normal(0.0, cfg.encoder_noise_std_rad, 12)
        q = q + self.encoder_offset  # the encoders' calibration offsets (randomize)
        r = self.robot
        feet = r.hip_array + leg_ik.forward(q.reshape(4, 3), self._l1, r.thigh_length,
                                            r.calf_length)  # trunk frame
        yaw_true = self.truth()[2]
        c, s = math.cos(yaw_true), math.sin(yaw_true)
        tilt = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]) @ rot  # roll / pitch only
        yaw = wrap_angle(self.est[2] + wz * dt)
        ce, se = math.cos(yaw), math.sin(yaw)
        r = np.array([[ce, -se, 0.0], [se, ce, 0.0], [0.0, 0.0, 1.0]]) @ tilt
        world = feet @ r.T  # foot-centre positions relative to the trunk, world axes
        # A foot sphere rolling on the ground moves its centre by radius x the calf's turn
        # (pitch: forward; roll: sideways); the contact point stays put, not the centre.
        pitch = math.asin(max(-1.0, min(1.0, -float(tilt[2, 0]))))
        roll = math.atan2(float(tilt[2, 1]), float(tilt[2, 2]))
        phi = np.stack([q[1::3] + q[2::3] + pitch, q[0::3] + roll], axis=1)
        phi_prev, self._phi_prev = self._phi_prev, phi
        touch = [False] * 4  # the foot contact sensors: a foot pressing on something
        d = self.data
        for g in d.contact.geom[:d.ncon].ravel().tolist():
            k = self._foot_slot.get(g)
            if k is not None:
                touch[k] = True
        stance = [a and b for a, b in zip(self.stance(), touch, strict=True)]
        prev, self._feet_prev = self._feet_prev, world
        both = [i for i in range(4) if stance[i] and self._stance_prev[i]]
        self._stance_prev = stance
        self.est[2] = yaw
        if prev is None or phi_prev is None:
            return
        if not both:  # the trot's switch of diagonal pairs: no foot stood at both steps
            self.est[:2] += self._v_leg * dt  # the trunk moves on: hold the last velocity
            return
        dr = self.robot.foot_radius * (phi[both] - phi_prev[both])  # (forward, -sideways) per foot
        rolled = np.stack([ce * dr[:, 0] + se * dr[:, 1], se * dr[:, 0] - ce * dr[:, 1]], axis=1)
        step = -np.mean(world[both, :2] - prev[both, :2] - rolled, axis=0)
        self.est[0] += float(step[0])
        self.est[1] += float(step[1])
        self._v_leg = step / dt

    def correct(self, dx: float, dy: float, dyaw: float) -> None:
        """Move the estimate by the map-frame correction ``p' = R(dyaw) p + (dx, dy)`` (a scan
        match, ``scan_match``): odometry and leg_odometry only; the legs' last foot offsets
        and velocity turn with it, so the next step carries no jump."""
        if self.mode not in ("odometry", "leg_odometry"):
            raise ValueError(f"a scan-match correction needs mode odometry or leg_odometry, "
                             f"not {self.mode}")
        c, s = math.cos(dyaw), math.sin(dyaw)
        x, y = float(self.est[0]), float(self.est[1])
        self.est[0] = c * x - s * y + dx
        self.est[1] = s * x + c * y + dy
        self.est[2] = wrap_angle(self.est[2] + dyaw)
        if self.mode == "leg_odometry":
            rz = np.array([[c, -s], [s, c]])
            self._v_leg = rz @ self._v_leg
            if self._feet_prev is not None:
                self._feet_prev = self._feet_prev.copy()
                self._feet_prev[:, :2] = self._feet_prev[:, :2] @ rz.T

    def _drift(self, walked: float) -> None:
        """Advance the drift by ``walked`` metres: a random-walk step per knot, linear between."""
        step = self.cfg.drift_m_per_m * math.sqrt(DRIFT_KNOT_M)
        if self._since < 0:
            self._since = 0.0
            self._knots[1] = self.rng.normal(0.0, step, 2)
        self._since += walked
        while self._since >= DRIFT_KNOT_M:
            self._since -= DRIFT_KNOT_M
            self._knots[0] = self._knots[1]
            self._knots[1] = self._knots[0] + self.rng.normal(0.0, step, 2)
        f = self._since / DRIFT_KNOT_M
        self.bias = (1.0 - f) * self._knots[0] + f * self._knots[1]

    def pose(self) -> Pose:
        """The estimate now (``noisy``: a fresh noise draw on every read)."""
        if self.mode == "ground_truth":
            return self.truth()
        if self.mode == "noisy":
            x, y, yaw = self.truth()
            n = self.rng.normal(0.0, 1.0, 3) * (self.cfg.noise_std_m, self.cfg.noise_std_m,
                                                self.cfg.yaw_noise_std_rad)
            return (x + self.bias[0] + n[0], y + self.bias[1] + n[1], wrap_angle(yaw + n[2]))
        return float(self.est[0]), float(self.est[1]), float(self.est[2])


def reframe(scan: Scan, truth: Pose, est: Pose) -> Scan:
    """``scan`` (taken at trunk pose ``truth``) as seen from the estimated trunk pose ``est``."""
    if truth == est:
        return scan
    dyaw = est[2] - truth[2]
    c, s = math.cos(dyaw), math.sin(dyaw)
    ox, oy = float(scan.origin[0]) - truth[0], float(scan.origin[1]) - truth[1]
    origin = np.array([est[0] + c * ox - s * oy, est[1] + s * ox + c * oy])
    return replace(scan, origin=origin, angles=np.asarray(scan.angles) + dyaw)


@dataclass(frozen=True)
class Sensed:
    """One sensing instant: sim time, the scan in the estimated frame, estimate and truth."""

    time: float
    scan: Scan
    est: Pose
    truth: Pose


class DelayLine:
    """The sensing of the last ``latency_s`` seconds; ``at(t)`` is the newest one taken at or
    before ``t - latency_s`` (the oldest kept when the run is younger than the delay)."""

    def __init__(self, latency_s: float) -> None:
        self.latency_s = float(latency_s)
        self._q: deque[Sensed] = deque()

    def push(self, s: Sensed) -> None:
        self._q.append(s)
        while len(self._q) > 1 and self._q[1].time <= s.time - self.latency_s - 1e-9:
            self._q.popleft()

    def moved(self, fn: Callable[[Sensed], Sensed]) -> None:
        """Every kept sensing replaced by ``fn(sensing)`` (a scan-match correction of the
        frame: a delayed scan must not be corrected twice)."""
        self._q = deque(fn(s) for s in self._q)

    def at(self, t: float) -> Sensed:
        due = [s for s in self._q if s.time <= t - self.latency_s + 1e-9]
        return due[-1] if due else self._q[0]
