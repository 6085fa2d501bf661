"""Actuation realism of a legged run (``robot.actuation``): the delay between the controller
computing a joint target and the motor acting on it, and the rate the motor PD runs at.

* The motor PD runs inside MuJoCo's affine actuators at every physics step: ``PD_RATE_HZ``
  (250 Hz, the 4 ms timestep; a Go1's motor boards run their PD faster, from the same
  encoders, so the PD itself sees no delay here either). The controller runs at 50 Hz.
* ``latency_s``: every joint target the controller writes reaches the motors this much later
  (the motor bus, the motor board's input buffering: a Go1's lag is ~20-30 ms; walk-these-ways
  randomizes 0-6 control steps). It is applied per physics step, so it is rounded to a
  multiple of the 4 ms timestep (halves up: 0.03 s is 8 steps, 0.032 s). What is delayed is
  the whole target, feed-forward included; the PD's feedback (joint position and velocity) is
  current.
* ``randomize.actuation_latency_s: [lo, hi]`` draws each run's delay uniformly instead
  (``randomize.py``, its own stream).
"""

from __future__ import annotations

import math
from collections import deque
from typing import Annotated

import mujoco
import numpy as np
from pydantic import Field

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.model import SIM_TIMESTEP_S
from trailblaze.sim.world.spec import StrictModel

PD_RATE_HZ: float = 1.0 / SIM_TIMESTEP_S
"""The motor PD's rate: every physics step, Hz."""
MAX_LATENCY_S: float = 0.2
"""Largest actuation delay a scenario may set, seconds."""


class Actuation(StrictModel):
    """What happens between the controller's joint targets and the motors (legged only)."""

    latency_s: Annotated[float, Field(ge=0, le=MAX_LATENCY_S)] = 0.0
    """Delay of every joint target from the controller to the motors, seconds (rounded to
    the 4 ms physics step; 0: none). A Go1's is ~0.02-0.03."""


class ActuationDelay:
    """Holds the controller's joint targets back by ``latency_s`` (a ``Walker.physics_hooks``
    entry and the walker's ``actuation``): ``command`` takes the target the controller just
    wrote into ``ctrl`` and puts the one due now in its place; after each physics step the
    one due at the next step."""

    wants_every_step = True

    def __init__(self, latency_s: float, model: mujoco.MjModel, data: mujoco.MjData,
                 prefix: str) -> None:
        self.steps = int(math.floor(latency_s / float(model.opt.timestep) + 0.5 + 1e-9))
        self.latency_s = self.steps * float(model.opt.timestep)
        self.act = np.array([model.actuator(prefix + n).id for n in C.ACTUATOR_NAMES])
        self._half = 0.5 * float(model.opt.timestep)
        self.reset(data)

    def reset(self, data: mujoco.MjData) -> None:
        """Forget queued targets: the motors hold the target in ``ctrl`` now."""
        self.queue: deque[tuple[float, np.ndarray]] = deque()
        self.applied = data.ctrl[self.act].copy()

    def command(self, data: mujoco.MjData) -> None:
        """Queue the target the controller wrote into ``ctrl``; ``ctrl`` gets the one due."""
        self.queue.append((float(data.time) + self.latency_s, data.ctrl[self.act].copy()))
        self._release(data)

    def _release(self, data: mujoco.MjData) -> None:
        t = float(data.time) + self._half
        q = self.queue
        while q and q[0][0] <= t:
            self.applied = q.popleft()[1]
        data.ctrl[self.act] = self.applied

    def after_physics_step(self, data: mujoco.MjData) -> None:
        self._release(data)
