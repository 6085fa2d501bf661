"""Settings, gait timing and the rigid-body figures of the convex-MPC stack (``sim/go1/mpc.py``)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np

from trailblaze.sim.go1.description import RobotDescription

TROT_OFFSETS: tuple[float, float, float, float] = (0.0, 0.5, 0.5, 0.0)  # FR, FL, RR, RL


@dataclass(frozen=True)
class MpcConfig:
    """Settings of the MPC stack (units in names).

    period_s / duty: trot cycle and stance share; swing_height_m: foot clearance at mid-swing;
    leg_height_m: hip-to-foot-centre height the body is held at; raibert_gain_s: velocity
    feedback on the foothold; horizon / dt_s: MPC steps and their length (horizon x dt_s about
    one gait cycle); mu: friction coefficient of the pyramid; fz_max_n: largest normal force of
    one foot; weights: state cost (roll, pitch, yaw, x, y, z, wx, wy, wz, vx, vy, vz);
    force_weight: cost per N^2 of force; touchdown_drop_m: swing ends this much below the
    nominal stance height (reaches down to uneven ground); velocity_ki [1/s] and
    velocity_int_limit [m/s]: integral correction of the commanded velocity from the measured.

    mu is the box pyramid's (|fx|, |fy| <= mu fz), which reaches sqrt(2) mu on the diagonals:
    it must sit inside MuJoCo's elliptic cone of the lowest floor friction the robot meets, and
    hardware_like draws the feet's friction from [0.4, 1.0] (0.4 / sqrt(2) = 0.28). At 0.5 the QP
    asked the feet for up to 0.71 fz sideways; on a floor of 0.43 a foot slid and the trunk
    rolled over (hardware_like seed 305). Measured on the loop of ``scripts.mpc_lag_walk`` at
    floor friction 0.35 (seeds 0-2, 20 ms lag): mu 0.5 fell 2 of 3, 0.3 walked 3 of 3.
    """

    period_s: float = 0.3
    duty: float = 0.5
    swing_height_m: float = 0.08
    leg_height_m: float = 0.26
    raibert_gain_s: float = 0.1
    horizon: int = 6
    dt_s: float = 0.05
    mu: float = 0.3
    fz_max_n: float = 150.0
    weights: tuple[float, ...] = (25.0, 25.0, 10.0, 2.0, 2.0, 50.0,
                                  0.5, 0.5, 1.0, 4.0, 4.0, 1.0)
    force_weight: float = 1e-5
    touchdown_drop_m: float = 0.015
    velocity_ki: float = 1.0
    velocity_int_limit: float = 0.15
    solve_every: int = 2


def mpc_config_for(robot: RobotDescription) -> MpcConfig:
    """The MPC's default settings for ``robot``: the Go1's ``MpcConfig()``; another model
    stands at its own stance height, swing height and touchdown drop scaled by its leg length,
    the largest foot force by its mass."""
    cfg = MpcConfig()
    if robot.is_go1:
        return cfg
    k = robot.gait_scale()
    return replace(cfg, leg_height_m=robot.stance_height,
                   swing_height_m=round(cfg.swing_height_m * k, 4),
                   touchdown_drop_m=round(cfg.touchdown_drop_m * k, 4),
                   fz_max_n=round(cfg.fz_max_n * max(1.0, robot.mass / 12.74), 1))


class MpcGait:
    """Trot schedule of the MPC stack; the same ``start`` / ``request_stop`` / ``walking`` /
    ``stop_requested`` / ``stance`` surface the waypoint follower drives."""

    def __init__(self, cfg: MpcConfig) -> None:
        self.cfg = cfg
        self.offsets = np.array(TROT_OFFSETS)
        self.reset()

    def reset(self) -> None:
        self.phase = 0.0
        self.walking = False
        self.stop_requested = False
        self.stance: list[bool] = [True] * 4
        self.swing_s = [0.0] * 4

    def start(self) -> None:
        self.walking = True
        self.stop_requested = False

    def request_stop(self) -> None:
        if self.walking:
            self.stop_requested = True

    def advance(self, dt: float) -> list[bool]:
        """Move the clock by dt [s]; which legs lift off this step (stance -> swing)."""
        c = self.cfg
        lifted = [False] * 4
        if not self.walking:
            self.stance = [True] * 4
            return lifted
        self.phase = (self.phase + dt / c.period_s) % 1.0
        touched = False
        for i in range(4):
            ph = (self.phase + self.offsets[i]) % 1.0
            st = ph < c.duty
            if st and not self.stance[i]:
                touched = True
            if not st and self.stance[i]:
                lifted[i] = True
            self.stance[i] = st
            self.swing_s[i] = 0.0 if st else (ph - c.duty) / (1.0 - c.duty)
        if touched and self.stop_requested:
            self.walking = False
            self.stop_requested = False
            self.stance = [True] * 4
            self.phase = round(self.phase * 2.0) / 2.0 % 1.0
            lifted = [False] * 4
        return lifted

    def schedule(self, n: int, dt: float) -> np.ndarray:
        """(n, 4) contact plan over the horizon: 1 stance, 0 swing."""
        if not self.walking:
            return np.ones((n, 4))
        t = self.phase + (np.arange(n)[:, None] + 1) * dt / self.cfg.period_s
        return (((t + self.offsets[None, :]) % 1.0) < self.cfg.duty).astype(float)


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def composite_inertia(model: mujoco.MjModel, data: mujoco.MjData, root: int
                      ) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass [kg], inertia about the COM in the root body's frame [kg m^2], COM in that frame
    [m]) of the subtree of body ``root`` in ``data``'s current pose (kinematics must be
    current)."""
    bodies = [b for b in range(model.nbody) if _in_subtree(model, b, root)]
    m = np.array([model.body_mass[b] for b in bodies])
    mass = float(m.sum())
    com = sum(m[k] * data.xipos[b] for k, b in enumerate(bodies)) / mass
    inertia = np.zeros((3, 3))
    for k, b in enumerate(bodies):
        rot = data.ximat[b].reshape(3, 3)
        ib = rot @ np.diag(model.body_inertia[b]) @ rot.T
        d = data.xipos[b] - com
        inertia += ib + m[k] * (d @ d * np.eye(3) - np.outer(d, d))
    r0 = data.xmat[root].reshape(3, 3)
    return mass, r0.T @ inertia @ r0, r0.T @ (com - data.xpos[root])


def _in_subtree(model: mujoco.MjModel, b: int, root: int) -> bool:
    while b > 0:
        if b == root:
            return True
        b = int(model.body_parentid[b])
    return b == root
