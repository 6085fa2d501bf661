"""How well the robot did what it was told (summary keys, docs/DESIGN.md): velocity tracking,
arrival and heading error per move, foot slip, torque use and near misses.

Sampled once per control step (``MotionWatch.update``, from ``RobotPlatform.on_step``) and at
each move's end (``move_ended``); measurement only, nothing here moves the robot.

* ``tracking_error_mps``: |commanded - true| planar body velocity (trunk frame), each side
  averaged over the last ``TRACK_WINDOW_S`` (one trot period: the trot's own sway within a
  period is not an error), while the robot is walking.
* ``arrival_error_m``: the true trunk position's distance from the move's target (the cell
  centre) when the move ended (arrived or timed out); ``heading_error_rad``: the true yaw's
  difference from the heading the walker holds, at the same moments.
* ``foot_slip_m``: how far the feet slid on the ground, summed over every stance: in each
  stance (a foot touching the ground at consecutive control steps) the horizontal velocity of
  the foot sphere's material point at the contact (centre velocity plus spin x lever) is
  integrated, and the length of that displacement counts. A rolling foot does not slip; the
  contact's own jitter back and forth within a stance cancels.
* ``torque_saturation_share``: the share of motor samples (12 motors x control steps) whose
  torque sat at the limit that step allowed (``actuator_forcerange``: the stall torque, or
  the torque-speed line with that motor model); ``peak_torque_share``: the largest |torque|
  over the nominal stall torque (``constants.TORQUE_LIMITS``).
* ``near_misses``: moves whose smallest clearance (exact, ``CollisionMonitor``) fell under
  ``NEAR_MISS_M`` without a touch.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import mujoco
import numpy as np

from trailblaze.sim.go1 import constants as C

TRACK_WINDOW_S = 0.34
"""Averaging window of the velocity-tracking error, seconds (the trot's period)."""
NEAR_MISS_M = 0.10
"""A move whose clearance fell under this without touching is a near miss, metres (a Go1's
tracking error over a cell move is of this size)."""


def _stats(v: list[float]) -> dict[str, float] | None:
    if not v:
        return None
    return {"median": round(float(np.median(v)), 6), "max": round(float(np.max(v)), 6)}


class MotionWatch:
    """The figures above, for one run's walker (``legged``: feet and motors too)."""

    def __init__(self, model: mujoco.MjModel, walker: Any, trunk: int, prefix: str,
                 legged: bool) -> None:
        self.model, self.walker, self.trunk, self.legged = model, walker, trunk, legged
        n = max(2, round(TRACK_WINDOW_S / walker.dt))
        self._err: deque[tuple[float, float]] = deque(maxlen=n)  # command - velocity
        self._sum = [0.0, 0.0]
        self.tracking: list[float] = []
        self.arrival: list[float] = []
        self.heading: list[float] = []
        self.slip_m = 0.0
        self.near_misses = 0
        self.move_clearances: list[float] = []
        self._res = np.zeros(6)
        if legged:
            self.feet = [model.geom(prefix + g).id for g in C.FOOT_GEOMS]
            self._slot = np.full(model.ngeom, -1)
            self._slot[self.feet] = np.arange(len(self.feet))
            self._stance = [[0.0, 0.0] for _ in self.feet]
            """Each touching foot's contact-point travel since it touched down, m."""
            root = model.body_rootid[model.geom_bodyid]
            self._is_robot = root == model.body_rootid[trunk]
            self.act = np.array([model.actuator(prefix + a).id for a in C.ACTUATOR_NAMES])
            self.stall = np.array([walker.robot.torque_limits[k]
                                   for k in range(len(self.act))])
            self.samples = 0
            self.saturated = 0
            self.peak = 0.0

    def update(self, data: mujoco.MjData) -> None:
        w = self.walker
        walking = bool(w.gait.walking) if self.legged else bool(w.cmd[0] or w.cmd[1])
        if walking:
            _, _, yaw = w.pose()
            c, s = math.cos(yaw), math.sin(yaw)
            if self.legged:
                vx, vy = data.qvel[w.root_d:w.root_d + 2].tolist()
            else:
                vx, vy = data.qvel[w.planar_dof[:2]].tolist()
            sample = (float(w.cmd[0]) - (c * vx + s * vy), float(w.cmd[1]) - (-s * vx + c * vy))
            q, acc = self._err, self._sum
            if len(q) == q.maxlen:
                old = q[0]
                acc[0] -= old[0]
                acc[1] -= old[1]
            q.append(sample)
            acc[0] += sample[0]
            acc[1] += sample[1]
            if len(q) == q.maxlen:  # |mean command - mean velocity| over the window
                self.tracking.append(math.hypot(acc[0], acc[1]) / len(q))
        elif self._err:
            self._err.clear()
            self._sum[:] = [0.0, 0.0]
        if not self.legged:
            return
        self._slip(data, w.dt)
        f = data.actuator_force[self.act]
        lo, hi = self.model.actuator_forcerange[self.act].T
        a = np.abs(f)
        self.saturated += int(np.count_nonzero(a >= np.where(f >= 0, hi, -lo) - 1e-6))
        self.samples += len(self.act)
        self.peak = max(self.peak, float((a / self.stall).max()))

    def _slip(self, data: mujoco.MjData, dt: float) -> None:
        n = data.ncon
        touching = [False] * len(self.feet)
        if n:
            geom = data.contact.geom[:n]
            slot = self._slot[geom]  # (n, 2): foot index or -1
            other = self._is_robot[geom[:, ::-1]]
            hit = (slot >= 0) & ~other
            m, res = self.model, self._res
            for k, side in zip(*np.nonzero(hit), strict=True):
                i = int(slot[k, side])
                if touching[i]:
                    continue
                touching[i] = True
                g = self.feet[i]
                mujoco.mj_objectVelocity(m, data, mujoco.mjtObj.mjOBJ_GEOM, g, res, 0)
                lx, ly, lz = (data.contact.pos[k] - data.geom_xpos[g]).tolist()
                wx, wy, wz, vx, vy, _ = res.tolist()
                st = self._stance[i]
                st[0] += (vx + wy * lz - wz * ly) * dt
                st[1] += (vy + wz * lx - wx * lz) * dt
        for i, on in enumerate(touching):  # a stance ended: how far that foot slid in it
            st = self._stance[i]
            if not on and (st[0] or st[1]):
                self.slip_m += math.hypot(st[0], st[1])
                st[0] = st[1] = 0.0

    def move_ended(self, data: mujoco.MjData, target_xy: tuple[float, float],
                   clearance_m: float | None) -> None:
        """A move's end: its arrival and heading error, and its clearance (None: no obstacle
        within the clearance cap)."""
        x, y, yaw = self.walker.pose()
        self.arrival.append(math.hypot(x - target_xy[0], y - target_xy[1]))
        ref = self.walker.yaw_ref
        if ref is not None:
            self.heading.append(abs((yaw - ref + math.pi) % (2 * math.pi) - math.pi))
        if clearance_m is not None:
            self.move_clearances.append(clearance_m)
            if 0.0 <= clearance_m < NEAR_MISS_M:
                self.near_misses += 1

    def report(self) -> dict[str, Any]:
        """The summary keys (docs/DESIGN.md)."""
        out: dict[str, Any] = {
            "tracking_error_mps": _stats(self.tracking),
            "arrival_error_m": _stats(self.arrival),
            "heading_error_rad": _stats(self.heading),
            "foot_slip_m": (round(self.slip_m + sum(math.hypot(*v) for v in self._stance), 6)
                            if self.legged else None),
            "torque_saturation_share": (round(self.saturated / self.samples, 6)
                                        if self.legged and self.samples else None),
            "peak_torque_share": round(self.peak, 6) if self.legged else None,
            "near_misses": self.near_misses,
        }
        return out


def empty_report() -> dict[str, Any]:
    """The keys with nothing measured (a run that failed before the robot was placed)."""
    return {"tracking_error_mps": None, "arrival_error_m": None, "heading_error_rad": None,
            "foot_slip_m": None, "torque_saturation_share": None, "peak_torque_share": None,
            "near_misses": 0}
