"""Model-based trot controller and waypoint follower (Walker) for the Go1-like robot.

Design (no learned policy): a kinematic trot plan (sim/go1/gait.py: Raibert foot placement,
swing trajectories, stance sweep at the commanded body twist) is mapped to joint targets by
analytic leg IK (sim/go1/ik.py). Joint-space PD runs inside MuJoCo's affine actuators at every
physics step (tau = kp (ctrl - q) - kd qdot, clamped to the Go1 torque limits); the Python
controller runs at control_dt and folds the feed-forward into the target,
ctrl = q_des + (tau_ff + (kd + b) qdot_des) / kp, where qdot_des is the IK joint velocity of the
plan and b the joint's nominal viscous damping (so neither damping fights the stance sweep)
and tau_ff = -J^T f is the stance-leg share of the body weight (gravity feed-forward) plus the
leg bias forces for swing legs. Stance-foot heights are commanded in the trunk frame, level;
ground contact turns a trunk height or roll/pitch error into a restoring push (plus
attitude_gain extra). Chosen over a stance-force QP for speed: a handful of numpy ops at
50 Hz, physics at 250 Hz. State: the IMU site sensors (framequat, gyro, velocimeter), height.

Planar mode ("not legged physics"): the same Walker API drives the planar velocity servos.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from trailblaze.sim.geometry import wrap_angle
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1 import ik as leg_ik
from trailblaze.sim.go1.description import GO1, RobotDescription
from trailblaze.sim.go1.gait import TrotGait
from trailblaze.sim.go1.model import RobotMode
from trailblaze.sim.go1.walker_config import (  # noqa: F401 - re-exported
    _DIVERGENCE_WARNINGS,
    FALL_MAX_TILT_RAD,
    FALL_MIN_TRUNK_HEIGHT_M,
    GRAVITY,
    ActuationHook,
    MoveResult,
    MoveStatus,
    PhysicsHook,
    WalkerConfig,
    _quat_to_mat,
    config_for,
)

_WARN_IDX = tuple(int(k) for k in _DIVERGENCE_WARNINGS)


class Walker:
    """Waypoint follower over a body-velocity controller, for either robot mode.

    Owns the robot's actuator ctrl (and, legged, its PD gains). Call reset_controller() after
    teleporting the robot with sim.go1.model.place_robot. One Walker per (model, data, prefix).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        mode: RobotMode = "legged",
        config: WalkerConfig | None = None,
        prefix: str = "",
        robot: RobotDescription = GO1,
    ) -> None:
        self.model, self.data, self.mode = model, data, mode
        self.robot = robot
        """The robot's figures (link lengths, hip offsets, home pose; ``sim.go1.description``)."""
        self.cfg = config or config_for(robot)
        self.prefix = prefix
        ctrl_dt = self.cfg.control_dt_s if mode == "legged" else self.cfg.planar_control_dt_s
        self.n_sub = max(1, round(ctrl_dt / model.opt.timestep))
        self.dt = self.n_sub * model.opt.timestep
        self.trunk_id = model.body(prefix + C.TRUNK_BODY).id
        self._xpos, self._xmat = data.xpos[self.trunk_id], data.xmat[self.trunk_id]  # views
        self._warnings = data.warning.number  # a view: MuJoCo's per-warning counts
        self.physics_hooks: list[PhysicsHook] = []
        """Observers called after physics steps (``CollisionMonitor``: contacts at the physics
        rate); each says per control step whether it wants every step."""
        self.pose_source: Callable[[], tuple[float, float, float]] | None = None
        """The pose walk_to steers by (the robot's estimate); None: the true ``pose()``."""
        self.ground_height: Callable[[np.ndarray], float | None] | None = None
        """Ground height [m] below a world point (uneven terrain); None: the plane z = 0."""
        self.fall_checks: list[Callable[[], str | None]] = []
        """Extra fall causes (a body-ground contact), checked after the built-in ones."""
        self.sensor_noise: Callable[[mujoco.MjData], tuple[np.ndarray, np.ndarray]] | None = None
        """(sensordata, qpos) the legged controller reads (IMU / encoder noise); None: true."""
        self.actuation: ActuationHook | None = None
        """Carries the joint targets to the motors (a delay); None: ``ctrl`` acts at once."""
        self.lag_s = 0.0
        """The robot's nominal actuation delay, s: > 0 selects ``lag_attitude_gain``."""
        self.cmd = np.zeros(3)
        self.yaw_ref: float | None = None
        self._warn0 = self._bad_warnings()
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
        self.l1 = [float(v) for v in self.robot.l1]
        self.hip_xy = [(float(h[0]), float(h[1])) for h in self.robot.hip_pos]
        self.lt, self.lc = self.robot.thigh_length, self.robot.calf_length
        self.mass = float(m.body_subtreemass[self.trunk_id])
        # Nominal joint damping (as compiled, not randomized): feed-forward with the PD's kd.
        self.damp = [float(v) for v in m.dof_damping[self.dadr]]
        adr = {n: m.sensor(p + n).adr[0] for n in (C.SENSOR_QUAT, C.SENSOR_GYRO, C.SENSOR_VEL)}
        self.s_quat, self.s_gyro, self.s_vel = (adr[C.SENSOR_QUAT], adr[C.SENSOR_GYRO],
                                                adr[C.SENSOR_VEL])
        root = m.joint(p + C.ROOT_JOINT)
        self.root_q = int(root.qposadr[0])
        self.root_d = int(root.dofadr[0])
        self.gait = TrotGait(cfg.gait, self.robot)
        self.q_prev: list[float] | None = None
        self.v_filt = [0.0, 0.0, 0.0]
        self.v_int = [0.0, 0.0, 0.0]
        self.v_ref = [0.0, 0.0, 0.0]

    def reset_controller(self) -> None:
        """Forget gait state: stand on nominal footholds (call after place_robot)."""
        self.cmd[:] = 0.0
        self.yaw_ref = None
        self._warn0 = self._bad_warnings()
        if self.actuation is not None:
            self.actuation.reset(self.data)
        if self.mode == "legged":
            self.gait.reset()
            self.q_prev = None
            self.v_filt = [0.0, 0.0, 0.0]
            self.v_ref = [0.0, 0.0, 0.0]
        self.v_int = [0.0, 0.0, 0.0]

    def _legged_control(self, cmd: np.ndarray) -> None:
        d, cfg = self.data, self.cfg
        sd, qpos = (d.sensordata, d.qpos) if self.sensor_noise is None else self.sensor_noise(d)
        qw, qx, qy, qz = sd[self.s_quat : self.s_quat + 4].tolist()
        vbx, vby, _ = sd[self.s_vel : self.s_vel + 3].tolist()
        wz_meas = float(sd[self.s_gyro + 2])
        vf, vi = self.v_filt, self.v_int
        vf[0] += 0.3 * (vbx - vf[0])
        vf[1] += 0.3 * (vby - vf[1])
        vf[2] += 0.3 * (wz_meas - vf[2])
        cx, cy, cw = float(cmd[0]), float(cmd[1]), float(cmd[2])
        # Reference model: the integral only corrects a steady-state mismatch (foot rolling,
        # compliance), not the body's transient lag behind a ramping command (windup).
        vr = self.v_ref
        tau = cfg.velocity_ref_tau_s
        a_ref = 1.0 if tau <= 0.0 else min(1.0, self.dt / tau)
        for a, c in enumerate((cx, cy, cw)):
            vr[a] += a_ref * (c - vr[a])
        if self.gait.walking:
            # Integral velocity correction of the stance sweep (foot rolling, compliance).
            ki, lim = cfg.velocity_ki * self.dt, cfg.velocity_int_limit
            for a in range(3):
                lim_a = lim * (2.5 if a == 2 else 1.0)
                vi[a] = max(-lim_a, min(lim_a, vi[a] - ki * (vf[a] - vr[a])))
        sweep = (cx + vi[0], cy + vi[1], cw + vi[2])
        # Raibert feedback compares the measured velocity with the command, not the sweep.
        v_rel = (vf[0] - cx + sweep[0], vf[1] - cy + sweep[1])
        feet = self.gait.step(self.dt, sweep, v_rel)
        # World z axis in the trunk frame (third row of world-from-trunk R): gravity direction.
        gx = 2.0 * (qx * qz - qw * qy)
        gy = 2.0 * (qy * qz + qw * qx)
        gz = 1.0 - 2.0 * (qx * qx + qy * qy)
        k = cfg.attitude_gain if self.lag_s <= 0.0 else cfg.lag_attitude_gain
        stance = self.gait.stance
        n_st = sum(stance)
        fmag = self.mass * GRAVITY / n_st if n_st else 0.0
        q_now = qpos[self.qadr].tolist()
        bias = d.qfrc_bias[self.dadr].tolist()
        q_prev = self.q_prev
        dt, kp, kd = self.dt, cfg.kp, cfg.kd
        lt, lc = self.lt, self.lc
        damp, lo, hi = self.damp, self.qlo, self.qhi
        out = [0.0] * 12
        q_next: list[float] = [0.0] * 12
        for i in range(4):
            fx, fy, fz = feet[i]
            hx, hy = self.hip_xy[i]
            # Level the trunk: z offset = height error of this hip due to roll/pitch, times k.
            fz += k * (hx * gx + hy * gy)
            l1 = self.l1[i]
            qn = leg_ik.inverse_leg(fx, fy, fz, l1, lt, lc)
            j = 3 * i
            if stance[i]:
                tau = leg_ik.foot_force_torque(q_now[j], q_now[j + 1], q_now[j + 2], l1,
                                               -fmag * gx, -fmag * gy, -fmag * gz, lt, lc)
            else:
                tau = bias[j : j + 3]
            for a in range(3):
                qa = qn[a]
                q_next[j + a] = qa
                qp = qa if q_prev is None else q_prev[j + a]
                qm = 0.5 * (qa + qp)
                qm = lo[j + a] if qm < lo[j + a] else hi[j + a] if qm > hi[j + a] else qm
                out[j + a] = qm + (tau[a] + (kd + damp[j + a]) * (qa - qp) / dt) / kp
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
        x, y, _ = self._xpos.tolist()
        m0, _, _, m3 = self._xmat[:4].tolist()
        return x, y, math.atan2(m3, m0)

    def planar_speed(self) -> float:
        """Trunk horizontal speed [m/s], world frame (origin of the trunk frame)."""
        if self.mode == "planar":
            vx, vy, _ = self.data.qvel[self.planar_dof].tolist()
            return math.hypot(vx, vy)
        v = self.data.qvel[self.root_d : self.root_d + 2].tolist()  # freejoint: world linear
        return math.hypot(v[0], v[1])

    def _bad_warnings(self) -> int:
        """Count of MuJoCo bad-qpos/qvel/qacc warnings (MuJoCo resets the state on each)."""
        (a, b, c), w = _WARN_IDX, self._warnings
        return int(w[a]) + int(w[b]) + int(w[c])

    def fall_reason(self) -> str | None:
        """None while upright; otherwise why the robot counts as fallen / diverged."""
        d = self.data
        if not (math.isfinite(sum(d.qpos.tolist())) and math.isfinite(sum(d.qvel.tolist()))):
            return "physics diverged"
        if self._bad_warnings() > self._warn0:
            return "physics diverged"
        if self.mode == "planar":  # only a check of the world's can fell it (a drop-off)
            return next((r for r in (c() for c in self.fall_checks) if r is not None), None)
        z = float(d.xpos[self.trunk_id, 2])  # above the local ground
        g = self.ground_height(d.xpos[self.trunk_id]) if self.ground_height else None
        z = z - g if g is not None else z
        z_min = self.robot.fall_min_trunk_height  # the Go1's: FALL_MIN_TRUNK_HEIGHT_M
        if z < z_min:
            return f"trunk height {z:.3f} m below {z_min} m"
        tilt = math.acos(max(-1.0, min(1.0, float(d.xmat[self.trunk_id, 8]))))
        if tilt > FALL_MAX_TILT_RAD:
            return f"trunk tilt {tilt:.2f} rad above {FALL_MAX_TILT_RAD} rad"
        return next((r for r in (c() for c in self.fall_checks) if r is not None), None)

    def control_step(self, cmd: np.ndarray) -> None:
        """Apply body-velocity command (vx, vy [m/s], yaw rate [rad/s], trunk frame) for one
        control period and step the physics."""
        if self.mode == "legged":
            self._legged_control(cmd)
            if self.actuation is not None:
                self.actuation.command(self.data)
        else:
            self._planar_control(cmd)
        hooks = [h for h in self.physics_hooks if h.wants_every_step]
        if not hooks:
            mujoco.mj_step(self.model, self.data, nstep=self.n_sub)
            return
        for _ in range(self.n_sub):  # the same steps as nstep=n_sub, with a look after each
            mujoco.mj_step(self.model, self.data)
            for h in hooks:
                h.after_physics_step(self.data)

    def stand(self, duration_s: float, on_control_step: Callable[[], None] | None = None) -> str:
        """Stand still for duration_s [s] sim time; returns "ok" or a fall reason.

        Legged: a running trot stops at the next touchdown, then all four feet hold their
        footholds at the nominal stance height (the home pose from place_robot).
        """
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
        heading_rad: float | None = None,
    ) -> MoveResult:
        """Walk through world-frame xy targets [m] in order, settling at the last one.

        Intermediate targets are passed within pass_tol_m without stopping; arrival needs the
        last target within arrive_tol_m and trunk speed below settle_speed_mps. The heading at
        the start is held. Ends with "arrived", "timeout" (sim time > timeout_s) or "fell".
        Heading: held at heading_rad [rad, world] if given, else at the heading kept from the
        previous move (the first move's start heading); the robot walks sideways/diagonally.
        """
        cfg = self.cfg
        targets = [
            tuple(float(v) for v in np.asarray(t, dtype=float).reshape(2)) for t in targets_xy
        ]
        if not targets:
            raise ValueError("walk_to needs at least one target")
        nav = self.pose_source or self.pose
        x, y, yaw0 = nav()
        if heading_rad is not None:
            self.yaw_ref = float(heading_rad)
        elif self.yaw_ref is None:
            self.yaw_ref = yaw0
        yaw_ref = self.yaw_ref
        legged = self.mode == "legged"
        t0 = float(self.data.time)
        dist = 0.0
        idx = 0
        last_x, last_y, _ = self.pose()
        vmax = cfg.max_speed_mps * (1.0 if legged else cfg.planar_speed_scale)
        dv_max = cfg.max_accel_mps2 * self.dt * (1.0 if legged else 10.0)
        if legged:
            self.gait.start()
        status: MoveStatus = "timeout"
        reason = f"not within {cfg.arrive_tol_m} m after {timeout_s} s"
        cmd = self.cmd
        known = None  # the true pose read after the last step, when it is also the nav pose
        while True:
            (x, y, yaw), known = known or nav(), None
            tx, ty = targets[idx]
            ex, ey = tx - x, ty - y
            final = idx == len(targets) - 1
            e_norm = math.hypot(ex, ey)
            if not final and e_norm < cfg.pass_tol_m:
                idx += 1
                continue
            if final and e_norm < cfg.arrive_tol_m:
                settled = self.planar_speed() < cfg.settle_speed_mps
                if legged:
                    if e_norm < cfg.stop_radius_m:
                        self.gait.request_stop()
                    settled = settled and not self.gait.walking
                if settled:
                    status, reason = "arrived", f"within {e_norm:.3f} m"
                    break
            elif legged and (not self.gait.walking or self.gait.stop_requested):
                self.gait.start()
            if float(self.data.time) - t0 > timeout_s:
                break
            # P-controller (full speed toward intermediate targets), capped and slew-limited.
            gain = cfg.pos_gain if final else vmax / max(e_norm, 1e-9)
            vwx, vwy = ex * gain, ey * gain
            v_norm = math.hypot(vwx, vwy)
            if v_norm > vmax:
                vwx, vwy = vwx * vmax / v_norm, vwy * vmax / v_norm
            c, s = math.cos(yaw), math.sin(yaw)
            dx = c * vwx + s * vwy - cmd[0]
            dy = -s * vwx + c * vwy - cmd[1]
            dn = math.hypot(dx, dy)
            if dn > dv_max:
                dx, dy = dx * dv_max / dn, dy * dv_max / dn
            cmd[0] += dx
            cmd[1] += dy
            cmd[2] = max(
                -cfg.max_yaw_rate, min(cfg.max_yaw_rate, cfg.yaw_gain * wrap_angle(yaw_ref - yaw))
            )
            self.control_step(cmd)
            if on_control_step is not None:
                on_control_step()
            x, y, yaw = pose = self.pose()
            known = pose if self.pose_source is None else None
            dist += math.hypot(x - last_x, y - last_y)
            last_x, last_y = x, y
            fell = self.fall_reason()
            if fell is not None:
                status, reason = "fell", fell
                break
        x, y, yaw = nav()
        if status == "arrived":
            cmd[:] = 0.0
        return MoveResult(
            status=status,
            reason=reason,
            xy=(x, y),
            yaw=yaw,
            elapsed_s=float(self.data.time) - t0,
            distance_m=dist,
        )
