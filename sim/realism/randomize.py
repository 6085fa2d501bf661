"""Domain randomization of a run (``randomize:``): payload, foot friction, motor strength, PD
gain spread, LiDAR mount offset, pushes, actuation delay, joint damping / friction loss,
trunk COM offset and link masses, each off unless set, drawn from the run's seed.

The draws come from the realism streams (``sim.episode.streams``: one generator for the body,
one for the pushes), so they repeat per seed and never move the arena, start or explorer
draws. They are applied to the compiled model after the walker is built: the controller keeps
its nominal figures (the trunk mass of its gravity feed-forward, its gains), as a real
controller does not know the payload or each motor's spread.
"""

from __future__ import annotations

import math
from collections.abc import Callable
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
_Latency = Annotated[float, Field(ge=0, le=0.2)]
_Speed = Annotated[float, Field(ge=0, le=5)]
OWN_STREAMS: tuple[str, ...] = ("actuation_latency_s", "joint_dynamics", "com_offset_m",
                                 "link_mass", "joint_offset_rad")
"""Fields drawn each from a stream of its own (``RunStreams.field``), so setting one never
moves another's draws; the older fields share the body stream in field order."""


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
    velocity_mps: tuple[_Speed, _Speed] | None = None
    """Push as a velocity change [min, max], m/s, drawn uniformly and added at once to the
    trunk's horizontal velocity (legged_gym's pushes: up to 1.0); when set, ``force_n`` and
    ``duration_s`` are not used."""

    @model_validator(mode="after")
    def _check(self) -> Push:
        _ordered(self.interval_s, "interval_s")
        _ordered(self.force_n, "force_n")
        _ordered(self.velocity_mps, "velocity_mps")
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
    actuation_latency_s: tuple[_Latency, _Latency] | None = None
    """Actuation delay [min, max], seconds (0 to 0.2), drawn uniformly per run in place of
    ``robot.actuation.latency_s`` (sim/realism/actuation.py)."""
    joint_dynamics: tuple[_Scale, _Scale] | None = None
    """Scale of each leg joint's damping and friction loss [min, max] (0 to 2), each drawn
    per joint (Menagerie's figures +-10 %: [0.9, 1.1])."""
    com_offset_m: Annotated[float, Field(ge=0, le=0.1)] | None = None
    """Trunk centre-of-mass error: x, y, z offsets, each uniform in [-v, v], metres
    (mujoco_playground: 0.05)."""
    link_mass: tuple[_Scale, _Scale] | None = None
    """Scale of every robot body's mass (and inertia with it) [min, max] (0 to 2), drawn per
    body (mujoco_playground: [0.9, 1.1])."""
    joint_offset_rad: Annotated[float, Field(ge=0, le=0.2)] | None = None
    """Encoder offset of each leg joint, uniform in [-v, v], radians (0 to 0.2), that the
    controller does not know about: the motor PD and every joint reading (the controller's,
    leg odometry's) see the joint at q + offset (a Go1's calibration error: 0.02)."""

    @model_validator(mode="after")
    def _check(self) -> Randomize:
        for name in ("payload_kg", "friction", "motor_strength", "actuation_latency_s",
                     "joint_dynamics", "link_mass"):
            _ordered(getattr(self, name), name)
        return self

    @property
    def active(self) -> bool:
        return any(getattr(self, k) is not None for k in type(self).model_fields)


def apply_randomization(r: Randomize, model: mujoco.MjModel, rng: np.random.Generator,
                        prefix: str, site: int,
                        own: Callable[[str], np.random.Generator] | None = None,
                        ) -> dict[str, Any]:
    """Draw and apply ``r``'s body variations to the compiled model (in place); the drawn
    values, rounded for the summary. Draw order is fixed (field order), each field drawing
    only when set; ``OWN_STREAMS`` fields draw from ``own(field)`` (default: ``rng``)."""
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
    stream = own or (lambda _name: rng)
    if r.actuation_latency_s is not None:
        lat = float(stream("actuation_latency_s").uniform(*r.actuation_latency_s))
        out["actuation_latency_s"] = round(lat, 5)
    if r.joint_dynamics is not None:
        g = stream("joint_dynamics")
        dofs = np.array([model.joint(prefix + n).dofadr[0] for n in C.JOINT_NAMES])
        sd = g.uniform(*r.joint_dynamics, size=len(dofs))
        sf = g.uniform(*r.joint_dynamics, size=len(dofs))
        model.dof_damping[dofs] *= sd
        model.dof_frictionloss[dofs] *= sf
        out["joint_damping_scale"] = [round(float(v), 4) for v in sd]
        out["joint_frictionloss_scale"] = [round(float(v), 4) for v in sf]
    if r.com_offset_m is not None:
        d = stream("com_offset_m").uniform(-r.com_offset_m, r.com_offset_m, size=3)
        model.body_ipos[trunk] += d
        out["com_offset_m"] = [round(float(v), 5) for v in d]
    if r.link_mass is not None:
        bodies = _robot_bodies(model, trunk)
        g = stream("link_mass").uniform(*r.link_mass, size=len(bodies))
        model.body_mass[bodies] *= g
        model.body_inertia[bodies] *= g[:, None]
        out["link_mass_scale"] = [round(float(v), 4) for v in g]
    if r.joint_offset_rad is not None:  # after the gains: b0 = b1 offset, kp (ctrl - q - offset)
        v = r.joint_offset_rad
        off = stream("joint_offset_rad").uniform(-v, v, size=len(acts))
        model.actuator_biasprm[acts, 0] += model.actuator_biasprm[acts, 1] * off
        out["joint_offset_rad"] = [round(float(x), 5) for x in off]
    return out


class EncoderOffset:
    """The walker's ``sensor_noise`` reader with the joint encoders' offsets: (sensordata,
    qpos) as ``inner`` reads them (None: the true ones, copied), each leg joint + its offset."""

    def __init__(self, model: mujoco.MjModel, prefix: str, offsets: Any,
                 inner: Callable[[mujoco.MjData], tuple[np.ndarray, np.ndarray]] | None) -> None:
        self.qadr = np.array([model.joint(prefix + n).qposadr[0] for n in C.JOINT_NAMES])
        self.offsets, self.inner = np.asarray(offsets, dtype=float), inner

    def __call__(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        sd, qpos = ((data.sensordata.copy(), data.qpos.copy()) if self.inner is None
                    else self.inner(data))
        qpos[self.qadr] += self.offsets
        return sd, qpos


def _robot_bodies(model: mujoco.MjModel, trunk: int) -> np.ndarray:
    """The trunk and every body below it, in body order."""
    ids = [b for b in range(model.nbody) if b == trunk or _below(model, b, trunk)]
    return np.array(ids)


def _below(model: mujoco.MjModel, b: int, root: int) -> bool:
    while b > 0:
        b = int(model.body_parentid[b])
        if b == root:
            return True
    return False


class Pusher:
    """Applies ``Push`` impulses to the trunk at random sim times (a ``Walker.physics_hooks``
    entry: sets ``xfrc_applied`` after each physics step for the next ones)."""

    wants_every_step = True

    def __init__(self, push: Push, model: mujoco.MjModel, rng: np.random.Generator,
                 prefix: str) -> None:
        self.cfg, self.rng = push, rng
        self.trunk = model.body(prefix + C.TRUNK_BODY).id
        self.root_d = int(model.joint(prefix + C.ROOT_JOINT).dofadr[0])
        self.count = 0
        self.next_t = float(rng.uniform(*push.interval_s))
        self.until = -1.0
        self.last_t: float | None = None
        """When the latest push began, sim seconds (None before the first)."""
        self.last_force_n = 0.0
        self.last_dv_mps: float | None = None
        """The latest push's velocity change (``velocity_mps`` pushes), m/s."""

    def after_physics_step(self, data: mujoco.MjData) -> None:
        t = float(data.time)
        if self.until >= 0 and t >= self.until:
            data.xfrc_applied[self.trunk, :3] = 0.0
            self.until = -1.0
        if t >= self.next_t and self.cfg.velocity_mps is not None:
            dv = float(self.rng.uniform(*self.cfg.velocity_mps))
            a = float(self.rng.uniform(0.0, 2 * math.pi))
            data.qvel[self.root_d:self.root_d + 2] += [dv * math.cos(a), dv * math.sin(a)]
            self.next_t = t + float(self.rng.uniform(*self.cfg.interval_s))
            self.count += 1
            self.last_t, self.last_dv_mps = t, dv
            self.last_force_n = 0.0
        elif t >= self.next_t:
            f = float(self.rng.uniform(*self.cfg.force_n))
            a = float(self.rng.uniform(0.0, 2 * math.pi))
            data.xfrc_applied[self.trunk, :3] = [f * math.cos(a), f * math.sin(a), 0.0]
            self.until = t + self.cfg.duration_s
            self.next_t = t + float(self.rng.uniform(*self.cfg.interval_s))
            self.count += 1
            self.last_t, self.last_force_n = t, f
