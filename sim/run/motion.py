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
        self._cmd: deque[tuple[float, float]] = deque(maxlen=n)
        self._vel: deque[tuple[float, float]] = deque(maxlen=n)
        self.tracking: list[float] = []
        self.arrival: list[float] = []
        self.heading: list[float] = []
        self.slip_m = 0.0
        self.near_misses = 0
        self.move_clearances: list[float] = []
        self._res = np.zeros(6)
        if legged:
            self.feet = [model.geom(prefix + g).id for g in C.FOOT_GEOMS]
            self._foot_of = {g: k for k, g in enumerate(self.feet)}
            self._stance = np.zeros((len(self.feet), 2))
            """Each touching foot's contact-point travel since it touched down, m."""
            root = model.body_rootid[model.geom_bodyid]
            self._robot = set(np.flatnonzero(root == model.body_rootid[trunk]).tolist())
            self.act = np.array([model.actuator(prefix + a).id for a in C.ACTUATOR_NAMES])
            self.stall = np.array([C.TORQUE_LIMITS[C.JOINT_KINDS[k % 3]]
                                   for k in range(len(self.act))])
            self.samples = 0
            self.saturated = 0
            self.peak = 0.0

    def update(self, data: mujoco.MjData) -> None:
        w = self.walker
        walking = bool(w.gait.walking) if self.legged else bool(np.any(w.cmd[:2] != 0.0))
        if walking:
            _, _, yaw = w.pose()
            c, s = math.cos(yaw), math.sin(yaw)
            if self.legged:
                vx, vy = data.qvel[w.root_d:w.root_d + 2].tolist()
            else:
                vx, vy = data.qvel[w.planar_dof[:2]].tolist()
            self._cmd.append((float(w.cmd[0]), float(w.cmd[1])))
            self._vel.append((c * vx + s * vy, -s * vx + c * vy))
            if len(self._cmd) == self._cmd.maxlen:
                cm, vm = np.mean(self._cmd, axis=0), np.mean(self._vel, axis=0)
                self.tracking.append(float(math.hypot(*(cm - vm))))
        else:
            self._cmd.clear()
            self._vel.clear()
        if not self.legged:
            return
        self._slip(data, w.dt)
        f = np.abs(data.actuator_force[self.act])
        lo, hi = self.model.actuator_forcerange[self.act].T
        limit = np.where(data.actuator_force[self.act] >= 0, hi, -lo)
        self.saturated += int(np.count_nonzero(f >= limit - 1e-6))
        self.samples += len(self.act)
        self.peak = max(self.peak, float(np.max(f / self.stall)))

    def _slip(self, data: mujoco.MjData, dt: float) -> None:
        seen: set[int] = set()
        m, res = self.model, self._res
        for k in range(data.ncon):
            con = data.contact[k]
            g1, g2 = int(con.geom1), int(con.geom2)
            for g, other in ((g1, g2), (g2, g1)):
                if g in self._foot_of and other not in self._robot and g not in seen:
                    seen.add(g)
                    mujoco.mj_objectVelocity(m, data, mujoco.mjtObj.mjOBJ_GEOM, g, res, 0)
                    lever = con.pos - data.geom_xpos[g]
                    v = res[3:] + np.cross(res[:3], lever)
                    self._stance[self._foot_of[g]] += v[:2] * dt
        for i, g in enumerate(self.feet):  # a stance ended: how far that foot slid in it
            if g not in seen and self._stance[i].any():
                self.slip_m += float(np.hypot(*self._stance[i]))
                self._stance[i] = 0.0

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
            "foot_slip_m": (round(self.slip_m + float(np.hypot(*self._stance.T).sum()), 6)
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
