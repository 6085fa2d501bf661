"""Model-based trot controller and waypoint follower (Walker) for the Go1-like robot.

Design (no learned policy): a kinematic trot plan (sim/gait.py: Raibert foot placement,
swing trajectories, stance sweep at the commanded body twist) is mapped to joint targets by
analytic leg IK (sim/leg_ik.py). Joint-space PD runs inside MuJoCo's affine actuators at every
physics step (tau = kp (ctrl - q) - kd qdot, clamped to the Go1 torque limits); the Python
controller runs at control_dt and folds the feed-forward into the target,
ctrl = q_des + (tau_ff + kd qdot_des) / kp, where qdot_des is the IK joint velocity of the plan
(so damping does not fight the stance sweep) and tau_ff = -J^T f is the stance-leg share of the
body weight (gravity feed-forward) plus the leg bias forces for swing legs. Stance-foot heights
are commanded in the trunk frame, level; ground contact turns a trunk height or roll/pitch
error into a restoring push (plus attitude_gain extra). This was chosen over a stance-force QP
for speed: the controller is a handful of numpy ops and can run at 50 Hz, physics at 250 Hz.
State comes from the IMU site sensors (framequat, gyro, velocimeter) and the trunk height.

Planar mode ("not legged physics"): the same Walker API drives the planar velocity servos.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import mujoco
import numpy as np

from sim import go1_constants as C
from sim import leg_ik
from sim.gait import GaitParams, TrotGait
from sim.robot import RobotMode

# Fall detection limits (checked every control step).
FALL_MIN_TRUNK_HEIGHT_M: float = 0.14  # trunk origin below this height above z=0 -> fell
FALL_MAX_TILT_RAD: float = 0.8  # angle between trunk z axis and world z above this -> fell
GRAVITY: float = 9.81  # m/s^2

MoveStatus = Literal["arrived", "timeout", "fell"]


@dataclass(frozen=True)
class WalkerConfig:
    """Walker settings (units in names; frames: commands in the trunk frame, targets in world).

    control_dt_s: controller period (physics substeps = control_dt_s / model timestep).
    kp / kd: joint PD gains [N m/rad, N m s/rad] written into the actuators.
    max_speed_mps: cap on the commanded planar speed; pos_gain: P gain [1/s] from position
    error to velocity; max_accel_mps2: command slew limit; yaw_gain / max_yaw_rate: heading hold
    (the heading at the start of a move is held; moves are walked sideways / diagonally).
    arrive_tol_m: final-target tolerance; settle_speed_mps: trunk speed below which the robot
    counts as settled; pass_tol_m: distance at which an intermediate target counts as passed.
    attitude_gain: extra stance-height correction per rad of roll/pitch error [m/(m rad)].
    """

    control_dt_s: float = 0.02
    kp: float = 60.0
    kd: float = 2.0
    gait: GaitParams = field(default_factory=GaitParams)
    max_speed_mps: float = 0.5
    pos_gain: float = 2.0
    max_accel_mps2: float = 2.0
    yaw_gain: float = 2.0
    max_yaw_rate: float = 1.0
    arrive_tol_m: float = 0.08
    settle_speed_mps: float = 0.1
    pass_tol_m: float = 0.2
    attitude_gain: float = 1.0
    planar_speed_scale: float = 1.0


@dataclass(frozen=True)
class MoveResult:
    """Outcome of Walker.walk_to.

    status: "arrived" | "timeout" | "fell" (physics divergence is "fell" with reason
    "physics diverged"); xy [m] and yaw [rad] final world pose; elapsed_s sim time;
    distance_m planar path length walked.
    """

    status: MoveStatus
    reason: str
    xy: tuple[float, float]
    yaw: float
    elapsed_s: float
    distance_m: float


def _quat_to_mat(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (world from trunk) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _wrap(a: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Walker:
    """Waypoint follower over a body-velocity controller, for either robot mode."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        mode: RobotMode = "legged",
        config: WalkerConfig | None = None,
        prefix: str = "",
    ) -> None:
        self.model, self.data, self.mode = model, data, mode
        self.cfg = config or WalkerConfig()
        self.prefix = prefix
        self.n_sub = max(1, round(self.cfg.control_dt_s / model.opt.timestep))
        self.dt = self.n_sub * model.opt.timestep
        self.trunk_id = model.body(prefix + C.TRUNK_BODY).id
        self.cmd = np.zeros(3)
        if mode == "legged":
            self._init_legged()
        elif mode == "planar":
            self.planar_act = np.array([model.actuator(prefix + n).id for n in C.PLANAR_ACTUATORS])
            self.planar_dof = np.array([model.joint(prefix + n).dofadr[0] for n in C.PLANAR_JOINTS])
        else:
            raise ValueError(f"unknown mode {mode!r}")

    # ------------------------------------------------------------------ legged controller
    def _init_legged(self) -> None:
        m, p, cfg = self.model, self.prefix, self.cfg
        joints = [m.joint(p + n) for n in C.JOINT_NAMES]
        self.qadr = np.array([j.qposadr[0] for j in joints])
        self.dadr = np.array([j.dofadr[0] for j in joints])
        self.act = np.array([m.actuator(p + n).id for n in C.ACTUATOR_NAMES])
        self.qlo = [float(j.range[0]) for j in joints]
        self.qhi = [float(j.range[1]) for j in joints]
        for a in self.act:  # single source of truth for the PD gains: the config
            m.actuator_gainprm[a, 0] = cfg.kp
            m.actuator_biasprm[a, 0:3] = [0.0, -cfg.kp, -cfg.kd]
        self.l1 = [float(v) for v in leg_ik.LEG_SIDE * C.THIGH_OFFSET_Y]
        self.hip_xy = [(float(h[0]), float(h[1])) for h in leg_ik.HIP_POS]
        self.mass = float(m.body_subtreemass[self.trunk_id])
        adr = {n: m.sensor(p + n).adr[0] for n in (C.SENSOR_QUAT, C.SENSOR_GYRO, C.SENSOR_VEL)}
        self.s_quat, self.s_gyro, self.s_vel = (
            adr[C.SENSOR_QUAT],
            adr[C.SENSOR_GYRO],
            adr[C.SENSOR_VEL],
        )
        root = m.joint(p + C.ROOT_JOINT)
        self.root_q = int(root.qposadr[0])
        self.gait = TrotGait(cfg.gait)
        self.q_prev: list[float] | None = None
        self.v_filt = [0.0, 0.0]

    def reset_controller(self) -> None:
        """Forget gait state: stand on nominal footholds (call after place_robot)."""
        self.cmd[:] = 0.0
        if self.mode == "legged":
            self.gait.reset()
            self.q_prev = None
            self.v_filt = [0.0, 0.0]

    def _legged_control(self, cmd: np.ndarray) -> None:
        d, cfg = self.data, self.cfg
        sd = d.sensordata
        qw, qx, qy, qz = sd[self.s_quat : self.s_quat + 4].tolist()
        vbx, vby, _ = sd[self.s_vel : self.s_vel + 3].tolist()
        self.v_filt[0] += 0.3 * (vbx - self.v_filt[0])
        self.v_filt[1] += 0.3 * (vby - self.v_filt[1])
        feet = self.gait.step(self.dt, cmd, self.v_filt)
        # World z axis in the trunk frame (third row of world-from-trunk R): gravity direction.
        gx = 2.0 * (qx * qz - qw * qy)
        gy = 2.0 * (qy * qz + qw * qx)
        gz = 1.0 - 2.0 * (qx * qx + qy * qy)
        k = cfg.attitude_gain
        stance = self.gait.stance
        n_st = sum(stance)
        fmag = self.mass * GRAVITY / n_st if n_st else 0.0
        q_now = d.qpos[self.qadr].tolist()
        bias = d.qfrc_bias[self.dadr].tolist()
        q_prev = self.q_prev
        dt, kp, kd = self.dt, cfg.kp, cfg.kd
        lo, hi = self.qlo, self.qhi
        out = [0.0] * 12
        q_next: list[float] = [0.0] * 12
        for i in range(4):
            fx, fy, fz = feet[i]
            hx, hy = self.hip_xy[i]
            # Level the trunk: z offset = height error of this hip due to roll/pitch, times k.
            fz += k * (hx * gx + hy * gy)
            l1 = self.l1[i]
            qn = leg_ik.inverse_leg(fx, fy, fz, l1)
            j = 3 * i
            if stance[i]:
                tau = leg_ik.foot_force_torque(
                    q_now[j],
                    q_now[j + 1],
                    q_now[j + 2],
                    l1,
                    -fmag * gx,
                    -fmag * gy,
                    -fmag * gz,
                )
            else:
                tau = bias[j : j + 3]
            for a in range(3):
                qa = qn[a]
                q_next[j + a] = qa
                qp = qa if q_prev is None else q_prev[j + a]
                qm = 0.5 * (qa + qp)
                qm = lo[j + a] if qm < lo[j + a] else hi[j + a] if qm > hi[j + a] else qm
                out[j + a] = qm + (tau[a] + kd * (qa - qp) / dt) / kp
        self.q_prev = q_next
        d.ctrl[self.act] = out

    # ------------------------------------------------------------------ planar controller
    def _planar_control(self, cmd: np.ndarray) -> None:
        yaw = self.pose()[2]
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy, wz = cmd
        self.data.ctrl[self.planar_act] = [c * vx - s * vy, s * vx + c * vy, wz]

    # ------------------------------------------------------------------ state and stepping
    def pose(self) -> tuple[float, float, float]:
        """Trunk world pose (x [m], y [m], yaw [rad])."""
        body = self.data.body(self.trunk_id)
        mat = body.xmat
        return float(body.xpos[0]), float(body.xpos[1]), math.atan2(mat[3], mat[0])

    def planar_speed(self) -> float:
        """Trunk horizontal speed [m/s], world frame."""
        body_vel = np.zeros(6)
        mujoco.mj_objectVelocity(
            self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, self.trunk_id, body_vel, 0
        )
        return float(math.hypot(body_vel[3], body_vel[4]))

    def fall_reason(self) -> str | None:
        """None while upright; otherwise why the robot counts as fallen / diverged."""
        d = self.data
        if not np.all(np.isfinite(d.qpos)) or not np.all(np.isfinite(d.qvel)):
            return "physics diverged"
        if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
            return "physics diverged"
        if self.mode == "planar":
            return None
        z = float(d.xpos[self.trunk_id, 2])
        if z < FALL_MIN_TRUNK_HEIGHT_M:
            return f"trunk height {z:.3f} m below {FALL_MIN_TRUNK_HEIGHT_M} m"
        tilt = math.acos(max(-1.0, min(1.0, float(d.xmat[self.trunk_id, 8]))))
        if tilt > FALL_MAX_TILT_RAD:
            return f"trunk tilt {tilt:.2f} rad above {FALL_MAX_TILT_RAD} rad"
        return None

    def control_step(self, cmd: np.ndarray) -> None:
        """Apply body-velocity command (vx, vy [m/s], yaw rate [rad/s], trunk frame) for one
        control period and step the physics."""
        if self.mode == "legged":
            self._legged_control(cmd)
        else:
            self._planar_control(cmd)
        mujoco.mj_step(self.model, self.data, nstep=self.n_sub)

    def stand(self, duration_s: float, on_control_step: Callable[[], None] | None = None) -> str:
        """Hold the home stance for duration_s [s] sim time; returns "ok" or a fall reason."""
        if self.mode == "legged":
            self.gait.request_stop()
        steps = max(1, round(duration_s / self.dt))
        zero = np.zeros(3)
        for _ in range(steps):
            self.control_step(zero)
            if on_control_step is not None:
                on_control_step()
            reason = self.fall_reason()
            if reason is not None:
                return reason
        return "ok"

    # ------------------------------------------------------------------ waypoint following
    def walk_to(
        self,
        targets_xy: Sequence[Sequence[float] | np.ndarray],
        timeout_s: float,
        on_control_step: Callable[[], None] | None = None,
    ) -> MoveResult:
        """Walk through world-frame xy targets [m] in order, settling at the last one.

        Intermediate targets are passed within pass_tol_m without stopping; arrival needs the
        last target within arrive_tol_m and trunk speed below settle_speed_mps. The heading at
        the start is held. Ends with "arrived", "timeout" (sim time > timeout_s) or "fell".
        """
        cfg = self.cfg
        targets = [np.asarray(t, dtype=float).reshape(2) for t in targets_xy]
        if not targets:
            raise ValueError("walk_to needs at least one target")
        x, y, yaw0 = self.pose()
        t0 = float(self.data.time)
        dist = 0.0
        idx = 0
        last_xy = np.array([x, y])
        vmax = cfg.max_speed_mps * (cfg.planar_speed_scale if self.mode == "planar" else 1.0)
        dv_max = cfg.max_accel_mps2 * self.dt * (10.0 if self.mode == "planar" else 1.0)
        if self.mode == "legged":
            self.gait.start()
        status: MoveStatus = "timeout"
        reason = f"not within {cfg.arrive_tol_m} m after {timeout_s} s"
        while True:
            x, y, yaw = self.pose()
            pos = np.array([x, y])
            err = targets[idx] - pos
            final = idx == len(targets) - 1
            e_norm = float(np.hypot(err[0], err[1]))
            if not final and e_norm < cfg.pass_tol_m:
                idx += 1
                continue
            if final and e_norm < cfg.arrive_tol_m:
                settled = self.planar_speed() < cfg.settle_speed_mps
                if self.mode == "legged":
                    self.gait.request_stop()
                    settled = settled and not self.gait.walking
                if settled:
                    status, reason = "arrived", f"within {e_norm:.3f} m"
                    break
            elif self.mode == "legged" and (not self.gait.walking or self.gait.stop_requested):
                self.gait.start()
            if float(self.data.time) - t0 > timeout_s:
                break
            # P-controller (full speed toward intermediate targets), capped and slew-limited.
            v_world = err * cfg.pos_gain if final else err / max(e_norm, 1e-9) * vmax
            v_norm = float(np.hypot(v_world[0], v_world[1]))
            if v_norm > vmax:
                v_world *= vmax / v_norm
            c, s = math.cos(yaw), math.sin(yaw)
            v_body = np.array([c * v_world[0] + s * v_world[1], -s * v_world[0] + c * v_world[1]])
            wz = max(-cfg.max_yaw_rate, min(cfg.max_yaw_rate, cfg.yaw_gain * _wrap(yaw0 - yaw)))
            new = np.array([v_body[0], v_body[1], wz])
            delta = new[:2] - self.cmd[:2]
            dn = float(np.hypot(delta[0], delta[1]))
            if dn > dv_max:
                delta *= dv_max / dn
            self.cmd[:2] += delta
            self.cmd[2] = wz
            self.control_step(self.cmd)
            if on_control_step is not None:
                on_control_step()
            x, y, _ = self.pose()
            dist += float(np.hypot(x - last_xy[0], y - last_xy[1]))
            last_xy[:] = (x, y)
            fell = self.fall_reason()
            if fell is not None:
                status, reason = "fell", fell
                break
        x, y, yaw = self.pose()
        if status == "arrived":
            self.cmd[:] = 0.0
        return MoveResult(
            status=status,
            reason=reason,
            xy=(x, y),
            yaw=yaw,
            elapsed_s=float(self.data.time) - t0,
            distance_m=dist,
        )
