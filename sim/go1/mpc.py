"""Convex-MPC locomotion stack (``robot.controller: mpc``), the second stack beside the
Raibert trot of ``sim/go1/walker.py``.

The same velocity-command interface (``sim/go1/stack.py``): a body-frame twist (vx, vy, wz)
every ``dt`` s (``WalkerConfig.control_dt_s``), with the shared waypoint follower
(``Walker.walk_to``) above it. Below the interface everything is its own:

* **Gait timing** (``MpcGait``): a trot scheduled by its own clock (period, duty, leg
  offsets), which also predicts the contact of every leg over the MPC horizon.
* **Ground reaction forces** from a convex MPC in the manner of Di Carlo et al. (2018,
  "Dynamic Locomotion in the MIT Cheetah 3 Through Convex Model-Predictive Control"): the
  robot as one rigid body (its whole mass and composite inertia, derived from the MuJoCo model
  at the home pose), dynamics linearised about the reference yaw, state (roll, pitch, yaw,
  position, world angular velocity, world linear velocity, gravity), a horizon of
  ``MpcConfig.horizon`` steps of ``MpcConfig.dt_s``. The condensed QP (forces of the four feet
  over the horizon; friction pyramids; the normal force of a leg the schedule has in swing
  capped at 0.01 N) is solved by OSQP every ``MpcConfig.solve_every`` control steps and at
  every change of the contact set (warm-started; the forces are held in between; a failed
  solve falls back to the body weight shared by the stance feet).
* **Stance legs**: the first step's forces through the leg Jacobians, tau = J^T (-R^T f),
  sent as torques through the actuators' PD (ctrl = q + (tau + kd qdot) / kp).
* **Swing legs**: a foot trajectory in the trunk frame from lift-off to a Raibert foothold
  (half the stance sweep plus velocity feedback), analytic IK, joint PD with the leg's bias
  forces fed forward.

State comes from the same IMU site sensors the walker reads (framequat, gyro, velocimeter) and
the leg encoders (height above the stance feet from leg kinematics): nothing from the
simulator's ground truth, so ``robot.control`` noise reaches it the same way.
"""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np
import osqp
from scipy import sparse

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1 import ik as leg_ik
from trailblaze.sim.go1.description import GO1, RobotDescription
from trailblaze.sim.go1.mpc_gait import MpcConfig, MpcGait, composite_inertia, mpc_config_for, skew
from trailblaze.sim.go1.walker import Walker
from trailblaze.sim.go1.walker_config import GRAVITY


class MpcWalker(Walker):
    """The waypoint follower of ``Walker`` over the convex-MPC legged controller.

    Planar mode is the walker's own (velocity servos); only the legged controller differs.
    ``solve_s`` / ``solves`` / ``failures`` count the QP's wall time and outcomes.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, mode: str = "legged",
                 config=None, prefix: str = "", mpc: MpcConfig | None = None,
                 robot: RobotDescription = GO1) -> None:
        self.mpc = mpc or mpc_config_for(robot)
        super().__init__(model, data, mode, config, prefix, robot)  # type: ignore[arg-type]

    # ------------------------------------------------------------------ set-up
    def _init_legged(self) -> None:
        m, d, p, cfg, mc = self.model, self.data, self.prefix, self.cfg, self.mpc
        joints = [m.joint(p + n) for n in C.JOINT_NAMES]
        self.qadr = np.array([j.qposadr[0] for j in joints])
        self.dadr = np.array([j.dofadr[0] for j in joints])
        self.act = np.array([m.actuator(p + n).id for n in C.ACTUATOR_NAMES])
        self.qlo = np.array([float(j.range[0]) for j in joints])
        self.qhi = np.array([float(j.range[1]) for j in joints])
        for a in self.act:
            m.actuator_gainprm[a, 0] = cfg.kp
            m.actuator_biasprm[a, 0:3] = [0.0, -cfg.kp, -cfg.kd]
        self.l1 = self.robot.l1_array
        self.hips = self.robot.hip_array
        self.lt, self.lc = self.robot.thigh_length, self.robot.calf_length
        mujoco.mj_kinematics(m, d)
        self.mass, self.inertia, self.com_b = composite_inertia(m, d, self.trunk_id)
        adr = {n: m.sensor(p + n).adr[0] for n in (C.SENSOR_QUAT, C.SENSOR_GYRO, C.SENSOR_VEL)}
        self.s_quat, self.s_gyro, self.s_vel = (adr[C.SENSOR_QUAT], adr[C.SENSOR_GYRO],
                                                adr[C.SENSOR_VEL])
        root = m.joint(p + C.ROOT_JOINT)
        self.root_q, self.root_d = int(root.qposadr[0]), int(root.dofadr[0])
        self.gait = MpcGait(mc)
        self.nominal = np.stack([np.zeros(4), self.l1, np.full(4, -mc.leg_height_m)], axis=1)
        self._setup_qp()
        self.solve_s = 0.0
        self.solves = 0
        self.failures = 0
        self.reset_legged_state()

    def _setup_qp(self) -> None:
        mc = self.mpc
        n = mc.horizon
        nu = 12 * n
        fric = np.array([[1, 0, -mc.mu], [-1, 0, -mc.mu], [0, 1, -mc.mu], [0, -1, -mc.mu],
                         [0, 0, 1.0]])
        self._a_fric = sparse.block_diag([fric] * (4 * n), format="csc")
        self._l = np.tile([-np.inf] * 4 + [0.0], 4 * n)
        self._u_stance = np.tile([0.0] * 4 + [mc.fz_max_n], 4 * n)
        self._u_swing = np.tile([0.0] * 4 + [0.01], 4 * n)
        self._pat = sparse.triu(np.ones((nu, nu)), format="csc")
        w = np.zeros(13)
        w[:12] = mc.weights
        self._lw = np.tile(w, n)
        self._qp = osqp.OSQP()
        self._qp.setup(self._pat, np.zeros(nu), self._a_fric, self._l, self._u_stance,
                       verbose=False, warm_starting=True, polishing=False, eps_abs=1e-3,
                       eps_rel=1e-3, max_iter=200, adaptive_rho=True)
        # P's upper triangle in CSC order (column-major, rows ascending within a column).
        rows = np.concatenate([np.arange(c + 1) for c in range(nu)])
        cols = np.concatenate([np.full(c + 1, c) for c in range(nu)])
        self._p_order = (rows, cols)

    def reset_legged_state(self) -> None:
        self.gait.reset()
        self.liftoff = self.nominal.copy()
        self.q_prev: np.ndarray | None = None
        self.v_int = [0.0, 0.0, 0.0]
        self.v_filt = [0.0, 0.0, 0.0]
        self.forces = np.zeros((4, 3))
        self._since = 10**9
        self._stance_solved: list[bool] = []

    def reset_controller(self) -> None:
        self.cmd[:] = 0.0
        self.yaw_ref = None
        self._warn0 = self._bad_warnings()
        if self.mode == "legged":
            self.reset_legged_state()
        else:
            self.v_int = [0.0, 0.0, 0.0]

    # ------------------------------------------------------------------ the MPC
    def _solve(self, x0: np.ndarray, xref: np.ndarray, r_feet: np.ndarray, yaw: float,
               contact: np.ndarray) -> np.ndarray | None:
        """Forces (4, 3) [N, world] of the horizon's first step, or None when OSQP fails."""
        mc = self.mpc
        n, dt = mc.horizon, mc.dt_s
        cy, sy = math.cos(yaw), math.sin(yaw)
        rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        i_inv = np.linalg.inv(rz @ self.inertia @ rz.T)
        a = np.eye(13)
        a[0:3, 6:9] = rz.T * dt
        a[3:6, 9:12] = np.eye(3) * dt
        a[11, 12] = -dt
        b = np.zeros((13, 12))
        for i in range(4):
            b[6:9, 3 * i:3 * i + 3] = i_inv @ skew(r_feet[i]) * dt
            b[9:12, 3 * i:3 * i + 3] = np.eye(3) * (dt / self.mass)
        # Condensed prediction X = Aqp x0 + Bqp U.
        powers = [np.eye(13)]
        for _ in range(n):
            powers.append(a @ powers[-1])
        aqp = np.vstack(powers[1:])
        apb = [p @ b for p in powers[:n]]
        bqp = np.zeros((13 * n, 12 * n))
        for k in range(n):
            for j in range(k + 1):
                bqp[13 * k:13 * k + 13, 12 * j:12 * j + 12] = apb[k - j]
        lw = self._lw
        bl = bqp.T * lw
        hess = 2.0 * (bl @ bqp)
        hess[np.diag_indices_from(hess)] += 2.0 * mc.force_weight
        grad = 2.0 * bl @ (aqp @ x0 - xref.reshape(-1))
        # A swing leg's normal force is capped at 0.01 N, not 0: equal bounds would make OSQP
        # treat the rows as equalities, re-weight them and factorise again on every change.
        u = np.maximum(self._u_stance * np.repeat(contact.reshape(-1), 5), self._u_swing)
        t0 = time.perf_counter()
        self._qp.update(Px=hess[self._p_order], q=grad, u=u)
        res = self._qp.solve(raise_error=False)
        self.solve_s += time.perf_counter() - t0
        self.solves += 1
        if res.info.status_val not in (1, 2) or res.x is None or not np.all(np.isfinite(res.x)):
            self.failures += 1
            return None
        return res.x[:12].reshape(4, 3)

    # ------------------------------------------------------------------ one control step
    def _legged_control(self, cmd: np.ndarray) -> None:
        d, cfg, mc = self.data, self.cfg, self.mpc
        sd, qpos = (d.sensordata, d.qpos) if self.sensor_noise is None else self.sensor_noise(d)
        quat = sd[self.s_quat:self.s_quat + 4]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat)
        rot = rot.reshape(3, 3)
        gyro = sd[self.s_gyro:self.s_gyro + 3]
        vb = sd[self.s_vel:self.s_vel + 3]
        q = qpos[self.qadr].reshape(4, 3)
        qv = d.qvel[self.dadr]
        # Integral velocity correction (foot slip, model error), only while walking.
        vf, vi = self.v_filt, self.v_int
        meas = (float(vb[0]), float(vb[1]), float(gyro[2]))
        for k in range(3):
            vf[k] += 0.3 * (meas[k] - vf[k])
        if self.gait.walking:
            ki, lim = mc.velocity_ki * self.dt, mc.velocity_int_limit
            for k in range(3):
                lk = lim * (2.5 if k == 2 else 1.0)
                vi[k] = max(-lk, min(lk, vi[k] - ki * (vf[k] - float(cmd[k]))))
        cx, cy, cw = (float(cmd[0]) + vi[0], float(cmd[1]) + vi[1], float(cmd[2]) + vi[2])
        lifted = self.gait.advance(self.dt)
        stance = self.gait.stance
        # Trunk frame, from the trunk origin.
        foot_b = leg_ik.forward(q, self.l1, self.lt, self.lc) + self.hips
        for i in range(4):
            if lifted[i]:
                self.liftoff[i] = foot_b[i] - self.hips[i]
        # Single rigid body state (relative position: the reference starts where it is).
        roll = math.atan2(rot[2, 1], rot[2, 2])
        pitch = -math.asin(max(-1.0, min(1.0, rot[2, 0])))
        yaw = math.atan2(rot[1, 0], rot[0, 0])
        r_feet = (rot @ (foot_b - self.com_b).T).T  # COM to feet, world axes
        st = [i for i in range(4) if stance[i]] or [0, 1, 2, 3]
        height = -float(np.mean(r_feet[st, 2]))
        w_world = rot @ gyro
        v_world = rot @ vb
        x0 = np.zeros(13)
        x0[0:3] = (roll, pitch, yaw)
        x0[5] = height
        x0[6:9] = w_world
        x0[9:12] = v_world
        x0[12] = GRAVITY
        n, dt = mc.horizon, mc.dt_s
        h_ref = mc.leg_height_m + float(self.com_b[2])
        cyaw, syaw = math.cos(yaw), math.sin(yaw)
        vwx, vwy = cyaw * cx - syaw * cy, syaw * cx + cyaw * cy
        ks = np.arange(1, n + 1) * dt
        xref = np.zeros((n, 13))
        xref[:, 2] = yaw + cw * ks
        xref[:, 3] = vwx * ks
        xref[:, 4] = vwy * ks
        xref[:, 5] = h_ref
        xref[:, 8] = cw
        xref[:, 9] = vwx
        xref[:, 10] = vwy
        xref[:, 12] = GRAVITY
        # A new QP every solve_every control steps and whenever the contact set changes; in
        # between the last forces are held (world frame).
        self._since += 1
        if self._since >= mc.solve_every or stance != self._stance_solved:
            contact = self.gait.schedule(n, dt)
            contact[0] = np.array(stance, dtype=float)
            f = self._solve(x0, xref, r_feet, yaw, contact)
            if f is None:
                f = np.zeros((4, 3))
                f[st, 2] = self.mass * GRAVITY / len(st)
            self.forces = f
            self._since = 0
            self._stance_solved = list(stance)
        f = self.forces
        f_b = (rot.T @ f.T).T
        jac = leg_ik.jacobian(q, self.l1, self.lt, self.lc)  # (4, 3, 3)
        tau_st = -np.einsum("nij,ni->nj", jac, f_b)
        # Swing legs: foot trajectory (trunk frame, hip-relative) -> IK -> joint PD.
        t_st = mc.duty * mc.period_s
        kr = mc.raibert_gain_s
        ex, ey = kr * (float(vb[0]) - cx), kr * (float(vb[1]) - cy)
        bias = d.qfrc_bias[self.dadr].reshape(4, 3)
        ctrl = np.zeros((4, 3))
        q_des = q.copy()
        for i in range(4):
            if stance[i]:
                ctrl[i] = q[i] + (tau_st[i] + cfg.kd * qv[3 * i:3 * i + 3]) / cfg.kp
                continue
            s = self.gait.swing_s[i]
            hx, hy = self.hips[i, 0], self.hips[i, 1]
            nom = self.nominal[i]
            td_x = nom[0] + 0.5 * t_st * (cx - cw * (nom[1] + hy)) + ex
            td_y = nom[1] + 0.5 * t_st * (cy + cw * (nom[0] + hx)) + ey
            td_z = nom[2] - mc.touchdown_drop_m
            blend = 0.5 - 0.5 * math.cos(math.pi * min(1.0, 1.2 * s))
            lo = self.liftoff[i]
            px = lo[0] + (td_x - lo[0]) * blend
            py = lo[1] + (td_y - lo[1]) * blend
            pz = lo[2] + (td_z - lo[2]) * blend + mc.swing_height_m * math.sin(math.pi * s)
            qn = np.array(leg_ik.inverse_leg(px, py, pz, float(self.l1[i]), self.lt, self.lc))
            qn = np.clip(qn, self.qlo[3 * i:3 * i + 3], self.qhi[3 * i:3 * i + 3])
            q_des[i] = qn
            qp = qn if self.q_prev is None else self.q_prev[i]
            ctrl[i] = qn + (bias[i] + cfg.kd * (qn - qp) / self.dt) / cfg.kp
        self.q_prev = q_des
        d.ctrl[self.act] = ctrl.reshape(-1)

    def cost_ms(self) -> float:
        """Mean wall time of one QP solve so far, milliseconds."""
        return 1000.0 * self.solve_s / max(1, self.solves)
