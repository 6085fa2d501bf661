"""Domain randomization of a run (``randomize:``): payload, foot friction, motor strength, PD
gain spread, LiDAR mount offset and pushes, each off unless set, drawn from the run's seed.

The draws come from the realism stream (``runner.realism_rngs``: one generator for the body,
one for the pushes), so they repeat per seed and never move the arena, start or explorer
draws. They are applied to the compiled model after the walker is built: the controller keeps
its nominal figures (the trunk mass of its gravity feed-forward, its gains), as a real
controller does not know the payload or each motor's spread.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

import mujoco
import numpy as np
from pydantic import Field, model_validator

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.world.spec import StrictModel

_Kg = Annotated[float, Field(ge=0, le=10)]
_Mu = Annotated[float, Field(gt=0, le=3)]
_Scale = Annotated[float, Field(gt=0, le=2)]
_Pos = Annotated[float, Field(gt=0, le=1000)]
_NonNeg = Annotated[float, Field(ge=0, le=1000)]


def _ordered(v: tuple[float, float] | None, what: str) -> None:
    if v is not None and v[0] > v[1]:
        raise ValueError(f"{what}: need min <= max, got [{v[0]}, {v[1]}]")


class Push(StrictModel):
    """Horizontal pushes on the trunk at random times (legged only)."""

    interval_s: tuple[_Pos, _Pos] = (2.0, 5.0)
    """Sim time between pushes [min, max], seconds, drawn uniformly (the first after one)."""
    force_n: tuple[_NonNeg, _NonNeg] = (20.0, 60.0)
    """Push force [min, max], newtons, drawn uniformly; the direction is uniform over 360
    degrees."""
    duration_s: Annotated[float, Field(gt=0, le=1)] = 0.1
    """How long each push lasts, seconds."""

    @model_validator(mode="after")
    def _check(self) -> Push:
        _ordered(self.interval_s, "interval_s")
        _ordered(self.force_n, "force_n")
        return self


class Randomize(StrictModel):
    """Per-seed variations of the robot (every field off unless set)."""

    payload_kg: tuple[_Kg, _Kg] | None = None
    """Mass added to the trunk [min, max], kg (0 to 10), drawn uniformly; the trunk's inertia
    grows in proportion (the load spread like the trunk)."""
    friction: tuple[_Mu, _Mu] | None = None
    """Foot-ground sliding friction coefficient [min, max] (0 to 3), drawn uniformly, one for
    all four feet (the feet's friction governs their contacts: priority 1)."""
    motor_strength: tuple[_Scale, _Scale] | None = None
    """Scale of each leg motor's torque limit [min, max] (0 to 2), drawn per motor."""
    pd_gain_spread: Annotated[float, Field(ge=0, le=0.5)] | None = None
    """Per-motor scale of the PD gains (kp and kd together), uniform in [1 - s, 1 + s]."""
    lidar_offset_m: Annotated[float, Field(ge=0, le=0.1)] | None = None
    """LiDAR mount error: x, y, z offsets of the sensor, each uniform in [-v, v], metres (the
    scan plane moves; the map still uses the sensor's true pose)."""
    push: Push | None = None
    """Pushes on the trunk."""

    @model_validator(mode="after")
    def _check(self) -> Randomize:
        for name in ("payload_kg", "friction", "motor_strength"):
            _ordered(getattr(self, name), name)
        return self

    @property
    def active(self) -> bool:
        return any(getattr(self, k) is not None for k in type(self).model_fields)


def apply_randomization(r: Randomize, model: mujoco.MjModel, rng: np.random.Generator,
                        prefix: str, site: int) -> dict[str, Any]:
    """Draw and apply ``r``'s body variations to the compiled model (in place); the drawn
    values, rounded for the summary. Draw order is fixed (field order), each field drawing
    only when set."""
    out: dict[str, Any] = {}
    trunk = model.body(prefix + C.TRUNK_BODY).id
    acts = np.array([model.actuator(prefix + n).id for n in C.ACTUATOR_NAMES])
    if r.payload_kg is not None:
        p = float(rng.uniform(*r.payload_kg))
        m0 = float(model.body_mass[trunk])
        model.body_mass[trunk] = m0 + p
        model.body_inertia[trunk] *= (m0 + p) / m0
        out["payload_kg"] = round(p, 4)
    if r.friction is not None:
        mu = float(rng.uniform(*r.friction))
        for n in C.FOOT_GEOMS:
            model.geom_friction[model.geom(prefix + n).id, 0] = mu
        out["friction"] = round(mu, 4)
    if r.motor_strength is not None:
        s = rng.uniform(*r.motor_strength, size=len(acts))
        model.actuator_forcerange[acts] *= s[:, None]
        out["motor_strength"] = [round(float(v), 4) for v in s]
    if r.pd_gain_spread is not None:
        g = rng.uniform(1 - r.pd_gain_spread, 1 + r.pd_gain_spread, size=len(acts))
        model.actuator_gainprm[acts, 0] *= g
        model.actuator_biasprm[acts, 1:3] *= g[:, None]
        out["pd_gain_scale"] = [round(float(v), 4) for v in g]
    if r.lidar_offset_m is not None:
        d = rng.uniform(-r.lidar_offset_m, r.lidar_offset_m, size=3)
        model.site_pos[site] += d
        out["lidar_offset_m"] = [round(float(v), 5) for v in d]
    return out


class Pusher:
    """Applies ``Push`` impulses to the trunk at random sim times (a ``Walker.physics_hooks``
    entry: sets ``xfrc_applied`` after each physics step for the next ones)."""

    wants_every_step = True

    def __init__(self, push: Push, model: mujoco.MjModel, rng: np.random.Generator,
                 prefix: str) -> None:
        self.cfg, self.rng = push, rng
        self.trunk = model.body(prefix + C.TRUNK_BODY).id
        self.count = 0
        self.next_t = float(rng.uniform(*push.interval_s))
        self.until = -1.0
        self.last_t: float | None = None
        """When the latest push began, sim seconds (None before the first)."""
        self.last_force_n = 0.0

    def after_physics_step(self, data: mujoco.MjData) -> None:
        t = float(data.time)
        if self.until >= 0 and t >= self.until:
            data.xfrc_applied[self.trunk, :3] = 0.0
            self.until = -1.0
        if t >= self.next_t:
            f = float(self.rng.uniform(*self.cfg.force_n))
            a = float(self.rng.uniform(0.0, 2 * math.pi))
            data.xfrc_applied[self.trunk, :3] = [f * math.cos(a), f * math.sin(a), 0.0]
            self.until = t + self.cfg.duration_s
            self.next_t = t + float(self.rng.uniform(*self.cfg.interval_s))
            self.count += 1
            self.last_t, self.last_force_n = t, f
