"""What a spinning 2-D LiDAR does that an instantaneous ray cast does not (``robot.lidar``).

* ``RollingScan`` (``scan_period_s`` > 0): the head turns once per ``scan_period_s`` and beam
  k of every turn is cast at ``(turn + k / beams) * scan_period_s``, from the pose the robot
  has then, while the physics runs (a ``Walker.physics_hooks`` entry: after each physics step
  it casts the beams that came due). A scan is the latest beam of every direction, stamped
  with the pose the robot has when it reads it: nothing deskews it, so a scan taken while
  the trunk moves or turns is skewed, its first beams measured from up to one scan period
  earlier (docs/SENSORS.md). The kinematics MuJoCo leaves in ``data`` after a step are those
  of the step's start, so a beam's time is ``data.time`` minus one timestep.
* ``clustered_dropout``: missing returns in runs of neighbouring beams (a dark, glossy or
  glancing patch spans several beams), a two-state Markov chain along the beams whose
  dropped share is ``rate`` and whose dropped runs are ``run`` beams long on average; an
  independent dropout at the same rate has runs of ``1 / (1 - rate)``.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import mujoco
import numpy as np

SKEW_HISTORY = 256
"""Scans whose skew a ``RollingScan`` keeps (``skew_at``): more than one delay line's worth."""


def clustered_dropout(n: int, rate: float, run: float, rng: np.random.Generator) -> np.ndarray:
    """Bool (n,): the beams that give no return, in runs of mean length ``run`` (>= 1)."""
    if not 0 <= rate < 1 or run < 1:
        raise ValueError(f"clustered dropout needs 0 <= rate < 1 and run >= 1, got {rate}, {run}")
    out = np.zeros(n, dtype=bool)
    if rate == 0:
        return out
    leave = 1.0 / run  # P(a dropped beam's neighbour returns)
    enter = min(1.0, rate * leave / (1.0 - rate))  # keeps the dropped share at rate
    i, dropped = 0, bool(rng.random() < rate)
    while i < n:
        length = int(rng.geometric(leave if dropped else enter))
        if dropped:
            out[i:i + length] = True
        i += length
        dropped = not dropped
    return out


class RollingScan:
    """The beams of a ``MujocoLidar`` cast one by one over ``period_s`` while the physics runs."""

    wants_every_step = True

    def __init__(self, lidar: Any, period_s: float) -> None:
        if not period_s > 0:
            raise ValueError(f"scan period must be > 0 s, got {period_s}")
        self.lidar, self.period_s = lidar, float(period_s)
        n = lidar.beams
        self.beam_dt = self.period_s / n
        self.dist = np.full(n, -1.0)
        self.geomid = np.full(n, -1, dtype=np.int32)
        self.time = np.full(n, np.nan)
        self.origin = np.zeros((n, 3))
        self.yaw = np.zeros(n)
        self.cs = np.stack([np.cos(lidar.offsets), np.sin(lidar.offsets)], axis=1)
        self._next: int | None = None  # global index of the next beam due
        self.history: deque[tuple[float, float, float, float]] = deque(maxlen=SKEW_HISTORY)
        """(stamp, skew_m, skew_rad, oldest beam's age) of each scan read."""

    def after_physics_step(self, data: mujoco.MjData) -> None:
        t = float(data.time) - float(self.lidar.model.opt.timestep)  # the kinematics' time
        last = math.floor(t / self.beam_dt + 1e-9)
        n = self.lidar.beams
        first = last - n + 1 if self._next is None else max(self._next, last - n + 1)
        if last < first:
            return
        self._next = last + 1
        k0, k1 = first % n, last % n + 1
        if k0 < k1:
            self._cast(data, k0, k1, t)
        else:  # the due beams wrap round the turn's end
            self._cast(data, k0, n, t)
            self._cast(data, 0, k1, t)

    def _cast(self, data: mujoco.MjData, k0: int, k1: int, t: float) -> None:
        """Cast beams k0..k1-1 from the LiDAR's pose now (the fast path of every step)."""
        lid = self.lidar
        origin = np.array(data.site_xpos[lid.site_id], dtype=float)
        if lid.tilt_with_body:
            m = np.asarray(data.site_xmat[lid.site_id]).reshape(3, 3)
            vec = self.cs[k0:k1] @ m[:, :2].T
        else:
            a = lid.heading(data) + lid.offsets[k0:k1]
            vec = np.zeros((k1 - k0, 3))
            vec[:, 0], vec[:, 1] = np.cos(a), np.sin(a)
        mujoco.mj_multiRay(lid.model, data, origin, vec.ravel(), lid._groups, 1, lid.body_id,
                           self.geomid[k0:k1], self.dist[k0:k1], None, k1 - k0, lid.max_range)
        self.time[k0:k1] = t
        self.origin[k0:k1] = origin
        self.yaw[k0:k1] = lid.heading(data)

    def collect(self, data: mujoco.MjData) -> None:
        """Fill the LiDAR's raw ranges, hit geoms and beam times with the latest beams (all
        cast now if the physics has not run yet) and note the scan's skew."""
        lid = self.lidar
        if self._next is None:
            self._cast(data, 0, lid.beams, float(data.time))
        lid._dist[:], lid.geomid[:] = self.dist, self.geomid
        lid.beam_times[:] = self.time
        now = np.asarray(data.site_xpos[lid.site_id], dtype=float)
        skew_m = float(np.max(np.hypot(*(self.origin[:, :2] - now[:2]).T)))
        turn = np.angle(np.exp(1j * (self.yaw - lid.heading(data))))
        stamp = float(data.time)
        self.history.append((stamp, skew_m, float(np.max(np.abs(turn))),
                             stamp - float(np.min(self.time))))

    def skew_at(self, stamp: float) -> tuple[float, float, float] | None:
        """(skew_m, skew_rad, oldest beam's age [s]) of the scan read at sim time ``stamp``."""
        for t, m, r, age in reversed(self.history):
            if abs(t - stamp) < 1e-9:
                return m, r, age
        return None
