"""The ground under an arena: flat, rough (a seeded heightfield), slope or steps, with its height
at any (x, y) and the ray cast that measures it in a compiled model.

Every ground geom is named ``floor`` or ``floor_*``, carries the floor collision bits and sits
in ``FLOOR_GEOM_GROUP`` (1), outside the LiDAR's ray group: a planar LiDAR never sees the
ground, so a slope or a step is not an obstacle on the map. Frames as in ``arena.py``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.description import GO1, RobotDescription
from trailblaze.sim.world.spec import Terrain

FLOOR_GEOM_GROUP: int = 1
"""Geom group of the ground: outside the LiDAR's ray group so scans never see it."""
MARGIN_M: float = 1.0
"""How far the ground reaches past the arena's edges (under the walls), metres."""
HFIELD_MIN_STEP_M: float = 0.05
"""Finest heightfield sample spacing, metres (coarser on big arenas: at most 1000 per axis)."""
_FLOOR_GROUP_ONLY = np.array([0, 1, 0, 0, 0, 0], dtype=np.uint8)
_RAY_NUDGE = np.array([1e-7, 0.7e-7, 0.0])
"""Offset of the downward ray: MuJoCo's ray misses a heightfield exactly at its sample
vertices (it reported z = 0 under 15 of 1600 vertex-aligned points, amplitude 0.04 m)."""


@dataclass(frozen=True)
class Ground:
    """A drawn ground: the terrain spec, the arena size and (rough) its height samples."""

    terrain: Terrain
    size_m: tuple[float, float]
    heights: np.ndarray | None = None
    """rough: (ny, nx) ground heights [m] on a regular grid over the arena plus MARGIN_M."""

    @property
    def kind(self) -> str:
        return self.terrain.kind

    def step_x(self) -> tuple[float, float]:
        """steps: the slab's [from, to] x, metres."""
        w = self.size_m[0]
        sx = self.terrain.step_x_m
        return (w / 2, 3 * w / 4) if sx is None else (float(sx[0]), float(sx[1]))

    def height_at(self, x: float, y: float) -> float:
        """Ground height [m] at world (x, y) (rough: bilinear between the samples)."""
        t = self.terrain
        if t.kind == "slope":
            return math.tan(math.radians(t.angle_deg)) * (x - self.size_m[0] / 2)
        if t.kind == "steps":
            x0, x1 = self.step_x()
            return t.step_height_m if x0 <= x <= x1 else 0.0
        if t.kind == "rough" and self.heights is not None:
            ny, nx = self.heights.shape
            w, h = self.size_m
            u = (x + MARGIN_M) / (w + 2 * MARGIN_M) * (nx - 1)
            v = (y + MARGIN_M) / (h + 2 * MARGIN_M) * (ny - 1)
            u, v = min(max(u, 0.0), nx - 1.0), min(max(v, 0.0), ny - 1.0)
            i0, j0 = min(int(v), ny - 2), min(int(u), nx - 2)
            fv, fu = v - i0, u - j0
            z = self.heights
            return float((1 - fv) * ((1 - fu) * z[i0, j0] + fu * z[i0, j0 + 1])
                         + fv * ((1 - fu) * z[i0 + 1, j0] + fu * z[i0 + 1, j0 + 1]))
        return 0.0

    def max_under(self, x: float, y: float, half: tuple[float, float]) -> float:
        """Highest ground [m] over the box of half extents ``half`` centred at (x, y)."""
        xs = np.linspace(x - half[0], x + half[0], 9)
        ys = np.linspace(y - half[1], y + half[1], 9)
        return max(self.height_at(float(a), float(b)) for a in xs for b in ys)

    def z_range(self) -> tuple[float, float]:
        """Lowest and highest ground over the arena plus its margin, metres."""
        if self.kind == "slope":
            a = math.radians(abs(self.terrain.angle_deg))
            e = math.tan(a) * (self.size_m[0] / 2 + MARGIN_M)
            return -e, e
        if self.kind == "steps":
            return 0.0, float(self.terrain.step_height_m)
        if self.kind == "rough" and self.heights is not None:
            return float(self.heights.min()), float(self.heights.max())
        return 0.0, 0.0

    def surface(self, max_cells: int = 250) -> tuple[np.ndarray, np.ndarray]:
        """A triangle mesh of the ground over the arena (for drawing, not physics): vertices
        (n, 3) on a grid of a third of the bumps' spacing, at most ``max_cells`` cells per
        axis (slope: one cell; steps: the slab's edges kept sharp), and triangles (m, 3) as
        vertex indices."""
        w, h = self.size_m
        fine = math.ceil(max(w, h) / (self.terrain.feature_m / 3))
        cells = 1 if self.kind in ("flat", "slope") else min(max_cells, fine)
        xs, ys = np.linspace(0.0, w, cells + 1), np.linspace(0.0, h, cells + 1)
        if self.kind == "steps":
            x0, x1 = self.step_x()
            edges = [x0 - 1e-3, x0, x1, x1 + 1e-3]
            xs, ys = np.unique(np.clip(np.concatenate([xs, edges]), 0.0, w)), ys[[0, -1]]
        z = np.array([[self.height_at(float(x), float(y)) for x in xs] for y in ys])
        gx, gy = np.meshgrid(xs, ys)
        verts = np.column_stack([gx.ravel(), gy.ravel(), z.ravel()])
        nx = len(xs)
        v = (np.arange(len(ys) - 1)[:, None] * nx + np.arange(nx - 1)[None, :]).ravel()
        tris = np.concatenate([np.column_stack([v, v + 1, v + nx + 1]),
                               np.column_stack([v, v + nx + 1, v + nx])])
        return verts, tris

    def add_to(self, spec: mujoco.MjSpec, friction: tuple[float, float, float],
               rgba: tuple[float, float, float, float]) -> None:
        """Add the ground's geoms (``floor``, ``floor_*``) to a world spec."""
        w, h = self.size_m
        common = dict(contype=C.FLOOR_CONTYPE, conaffinity=C.FLOOR_CONAFFINITY,
                      group=FLOOR_GEOM_GROUP, friction=list(friction), condim=3, rgba=list(rgba))
        half = [w / 2 + MARGIN_M, h / 2 + MARGIN_M]
        if self.kind == "rough" and self.heights is not None:
            ny, nx = self.heights.shape
            top = float(self.heights.max())
            norm = self.heights / top if top > 0 else self.heights
            spec.add_hfield(name="floor_hfield", size=[half[0], half[1], max(top, 1e-6), 0.1],
                            nrow=ny, ncol=nx, userdata=norm.ravel().tolist())
            spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_HFIELD,
                                    hfieldname="floor_hfield", pos=[w / 2, h / 2, 0.0], **common)
            return
        if self.kind == "slope":
            a = math.radians(self.terrain.angle_deg)
            quat = [math.cos(-a / 2), 0.0, math.sin(-a / 2), 0.0]  # rises along +x
            spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                                    pos=[w / 2, h / 2, 0.0], quat=quat,
                                    size=[half[0] / math.cos(a), half[1], 0.05], **common)
            return
        spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                                pos=[w / 2, h / 2, 0.0], size=[*half, 0.05], **common)
        if self.kind == "steps" and self.terrain.step_height_m > 0:
            x0, x1 = self.step_x()
            sh = float(self.terrain.step_height_m)
            spec.worldbody.add_geom(name="floor_step", type=mujoco.mjtGeom.mjGEOM_BOX,
                                    pos=[(x0 + x1) / 2, h / 2, sh / 2],
                                    size=[(x1 - x0) / 2, h / 2, sh / 2], **common)


def draw_ground(terrain: Terrain, size_m: tuple[float, float],
                rng: np.random.Generator | None) -> Ground:
    """The ground of ``terrain`` over a ``size_m`` arena; rough draws its noise from ``rng``:
    uniform [0, 1] values every ``feature_m``, bilinear onto the heightfield samples, scaled
    so the heights span exactly [0, amplitude_m]."""
    w, h = (float(v) for v in size_m)
    if terrain.kind != "rough":
        return Ground(terrain, (w, h))
    if rng is None:
        raise ValueError("rough terrain needs a random generator")
    ext = (w + 2 * MARGIN_M, h + 2 * MARGIN_M)
    step = max(HFIELD_MIN_STEP_M, max(ext) / 1000)
    nx, ny = (round(e / step) + 1 for e in ext)
    kx, ky = (max(2, math.ceil(e / terrain.feature_m) + 1) for e in ext)
    coarse = rng.uniform(0.0, 1.0, size=(ky, kx))
    u = np.linspace(0, kx - 1, nx)
    v = np.linspace(0, ky - 1, ny)
    rows = np.stack([np.interp(u, np.arange(kx), r) for r in coarse])  # (ky, nx)
    fine = np.stack([np.interp(v, np.arange(ky), c) for c in rows.T], axis=1)  # (ny, nx)
    lo, hi = float(fine.min()), float(fine.max())
    norm = (fine - lo) / (hi - lo) if hi > lo else np.zeros_like(fine)
    return Ground(terrain, (w, h), norm * float(terrain.amplitude_m))


def ground_below(model: mujoco.MjModel, data: mujoco.MjData, point: np.ndarray) -> float | None:
    """Height [m] of the ground (geom group 1 only) straight below ``point``, by ``mj_ray``;
    None when no ground lies below."""
    geomid = np.array([-1], dtype=np.int32)
    pnt = np.asarray(point, dtype=float).reshape(3) + _RAY_NUDGE
    dist = mujoco.mj_ray(model, data, pnt, np.array([0.0, 0.0, -1.0]), _FLOOR_GROUP_ONLY, 1, -1,
                         geomid)
    return None if dist < 0 else float(pnt[2] - dist)


FALL_BODIES: tuple[str, ...] = ("trunk", "hip", "thigh")
"""Robot bodies (name suffixes) whose touching the ground is a fall; a calf (knee, shin)
touching it is a stumble, counted but not a fall."""


class GroundContactMonitor:
    """Counts contact events between the ground and robot geoms other than the feet (knees,
    shins, hips, trunk) at the physics rate: an event begins at the first step in contact
    after at least ``gap_s`` without one. ``fall_reason`` names the first trunk / hip / thigh
    contact (a ``Walker.fall_checks`` entry)."""

    wants_every_step = True

    def __init__(self, model: mujoco.MjModel, prefix: str = "", gap_s: float = 0.2) -> None:
        self.model, self.gap_s, self.dt = model, gap_s, float(model.opt.timestep)
        self.is_ground = (model.geom_group == FLOOR_GEOM_GROUP) & (model.geom_bodyid == 0)
        feet = {model.geom(prefix + n).id for n in C.FOOT_GEOMS}
        self.is_body = model.geom_group == C.ROBOT_GEOM_GROUP
        self.is_body[list(feet)] = False
        self.count = 0
        self.events: list[str] = []
        self.fall: str | None = None
        self._last = -np.inf
        self._t = 0.0

    def after_physics_step(self, data: mujoco.MjData) -> None:
        self._t += self.dt
        n = data.ncon
        if not n:
            return
        g1, g2 = data.contact.geom1[:n], data.contact.geom2[:n]
        hit = (self.is_ground[g1] & self.is_body[g2]) | (self.is_ground[g2] & self.is_body[g1])
        if not hit.any():
            return
        k = int(np.flatnonzero(hit)[0])
        geom = int(g2[k] if self.is_ground[g1[k]] else g1[k])
        body = self.model.body(int(self.model.geom_bodyid[geom])).name
        if self._t - self._last > self.gap_s + 1e-12:
            self.count += 1
            self.events.append(body)
        self._last = self._t
        if self.fall is None and body.split("/")[-1].split("_")[-1] in FALL_BODIES:
            self.fall = f"ground contact: {body} touched the ground"

    def fall_reason(self) -> str | None:
        """The first trunk / hip / thigh ground contact, None before one."""
        return self.fall


class SupportPlane:
    """The robot's own estimate of the ground it stands on, for the LiDAR's floor filter: the
    least-squares plane through the feet's soles where each last stood (``update`` every
    control step with the gait's stance flags). A real Go1 has the same from its joint encoders,
    the IMU's attitude and the foot contact switches; it does not know the ground's height
    anywhere else (the ground truth ``Ground.height_at`` stays the harness's). Before three
    feet have stood it is the level plane through the lowest sole seen (or z = 0)."""

    def __init__(self, model: mujoco.MjModel, stance: Callable[[], Sequence[bool]],
                 prefix: str = "", robot: RobotDescription = GO1) -> None:
        self.stance = stance
        self.foot_radius = robot.foot_radius
        self.geoms = np.array([model.geom(prefix + n).id for n in C.FOOT_GEOMS])
        self.soles = np.full((len(self.geoms), 3), np.nan)
        """Each foot's sole point when it last stood, world frame, metres (NaN: not yet)."""

    def update(self, data: mujoco.MjData) -> None:
        """Record the soles of the feet now in stance."""
        down = np.flatnonzero(np.asarray(self.stance(), dtype=bool))
        if down.size:
            self.soles[down] = data.geom_xpos[self.geoms[down]]
            self.soles[down, 2] -= self.foot_radius

    def coefficients(self) -> tuple[float, float, float]:
        """(a, b, c) of the plane z = a + b x + c y."""
        known = self.soles[~np.isnan(self.soles[:, 0])]
        if len(known) < 3:
            return (float(known[:, 2].min()) if len(known) else 0.0), 0.0, 0.0
        a = np.column_stack([np.ones(len(known)), known[:, 0], known[:, 1]])
        coef, *_ = np.linalg.lstsq(a, known[:, 2], rcond=None)
        return float(coef[0]), float(coef[1]), float(coef[2])

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The plane's height [m] at world points (x, y)."""
        a, b, c = self.coefficients()
        return a + b * np.asarray(x) + c * np.asarray(y)
