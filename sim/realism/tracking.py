"""A robot's velocity tracking (``robot.tracking``): how the body velocity follows a body-frame
twist command, per axis (vx, vy, wz) a gain, a bias, one first-order lag and white noise:

    lag_s * dv/dt = gain * cmd + bias - v,   measured v = v + noise

``trailblaze calibrate`` fits it from a log of the user's robot (``sim/realism/calibrate.py``);
planar runs apply it between the waypoint follower's command and the trunk's velocity servos
(``TrackedWalker``), so a planar run moves like the logged robot instead of like an ideal
servo. Legged runs have their own tracking, the stack's; ``scripts/tracking_log.py`` logs it
so the same fit describes it (docs/LOCOMOTION.md).
"""

from __future__ import annotations

import math
from typing import Annotated

import mujoco
import numpy as np
from pydantic import Field

from trailblaze.sim.go1.walker import Walker
from trailblaze.sim.world.spec import StrictModel

_Gain = Annotated[float, Field(ge=0, le=5)]
_Bias = Annotated[float, Field(ge=-2, le=2)]
_Noise = Annotated[float, Field(ge=0, le=2)]


class Tracking(StrictModel):
    """Velocity tracking of the body-frame command (vx [m/s], vy [m/s], wz [rad/s])."""

    gain: tuple[_Gain, _Gain, _Gain] = (1.0, 1.0, 1.0)
    """Steady-state velocity per unit of command, per axis (vx, vy, wz)."""
    lag_s: Annotated[float, Field(ge=0, le=5)] = 0.0
    """Time constant of the first-order lag from command to velocity, seconds (0: none)."""
    bias: tuple[_Bias, _Bias, _Bias] = (0.0, 0.0, 0.0)
    """Constant velocity offset per axis, m/s, m/s, rad/s."""
    noise_std: tuple[_Noise, _Noise, _Noise] = (0.0, 0.0, 0.0)
    """White noise on the velocity per axis, standard deviation (m/s, m/s, rad/s), drawn each
    control step."""


class TrackedWalker(Walker):
    """The planar walker whose servos follow the command through ``Tracking``."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, tracking: Tracking,
                 rng: np.random.Generator, prefix: str = "") -> None:
        super().__init__(model, data, "planar", prefix=prefix)
        self.tracking = tracking
        self.rng = rng
        self.gain = np.array(tracking.gain)
        self.bias = np.array(tracking.bias)
        self.noise = np.array(tracking.noise_std)
        self.alpha = 1.0 if tracking.lag_s <= 0 else 1.0 - math.exp(-self.dt / tracking.lag_s)
        self.v = np.zeros(3)

    def reset_controller(self) -> None:
        super().reset_controller()
        self.v = np.zeros(3)

    def _planar_control(self, cmd: np.ndarray) -> None:
        self.v += self.alpha * (self.gain * cmd + self.bias - self.v)
        v = self.v
        if self.noise.any():
            v = v + self.rng.normal(0.0, 1.0, 3) * self.noise
        super()._planar_control(v)


def response(cmd: np.ndarray, dt: float, gain: float, lag_s: float, bias: float,
             v0: float = 0.0) -> np.ndarray:
    """The noiseless velocity of one axis under ``cmd`` sampled every ``dt`` s (zero-order
    hold), starting at ``v0``: the model the fit and ``TrackedWalker`` share."""
    a = 0.0 if lag_s <= 0 else math.exp(-dt / lag_s)
    out = np.empty(len(cmd))
    v = v0
    for k, u in enumerate(np.asarray(cmd, dtype=float).tolist()):
        out[k] = v
        v = a * v + (1.0 - a) * (gain * u + bias)
    return out
