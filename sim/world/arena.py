"""MuJoCo arenas: floor, boundary walls and cylinder/box obstacles built with MjSpec from a spec.

The arena's ground truth is a ``World`` rasterized by ``policy.mapping.worlds.rasterize``
from exactly the obstacles placed in MuJoCo, so the grid world and the physics world agree
by construction. Frames: world x east, y north, z up, metres; the arena's lower-left corner
is world (0, 0) and is the outer corner of grid cell (0, 0) (``GridSpec.origin``).

Geom scheme (see ``sim/go1/constants.py``): obstacles and walls are in geom group
``WORLD_GEOM_GROUP`` (0) with the obstacle collision bits; the floor has the floor bits and
sits in ``FLOOR_GEOM_GROUP`` (1) so LiDAR rays, which cast against group 0 only, never hit
it. Geom names: ``cylinder_{k}`` / ``box_{k}`` (k = row in ``World.circles`` / ``World.boxes``),
``wall_west|east|south|north`` and ``floor``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import NamedTuple

import mujoco
import numpy as np

from trailblaze.policy.mapping.grid import GridSpec
from trailblaze.policy.mapping.worlds import (
    World,
    WorldConfig,
    WorldError,
    check_start,
    generate_world,
    largest_free_region,
    world_from_obstacles,
)
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.model import RobotMode, attach_robot, place_robot
from trailblaze.sim.world.lidar import add_rangefinder_ring, park_rangefinders, ring_sensor_ids

FLOOR_GEOM_GROUP: int = 1
"""Geom group of the floor: outside the LiDAR's ray group so scans never see it."""
FLOOR_FRICTION: tuple[float, float, float] = (1.0, 0.02, 0.01)
"""Sliding, torsional, rolling friction of the floor (the feet use their own by priority)."""
OBSTACLE_RGBA: tuple[float, float, float, float] = (0.55, 0.45, 0.35, 1.0)
WALL_RGBA: tuple[float, float, float, float] = (0.6, 0.6, 0.65, 1.0)
FLOOR_RGBA: tuple[float, float, float, float] = (0.85, 0.85, 0.8, 1.0)
WALL_NAMES: tuple[str, str, str, str] = ("wall_west", "wall_east", "wall_south", "wall_north")
_EPS = 1e-9


@dataclass(frozen=True)
class CylinderSpec:
    """Randomly placed upright cylinders (the paper's circular obstacles)."""

    count: int = 45
    """Number of cylinders; centres uniform over the arena, overlaps allowed."""
    radius: tuple[float, float] = (1.0, 3.0)
    """Radius range [min, max], metres, drawn uniformly."""
    height: float = 1.0
    """Height above the floor, metres (also used for explicit circles); > LiDAR height."""


@dataclass(frozen=True)
class BoxSpec:
    """Randomly placed axis-aligned boxes (the paper's lab blocks)."""

    count: int = 0
    """Number of boxes; centres uniform over the arena, overlaps allowed."""
    half: tuple[float, float] = (0.25, 1.0)
    """Half-extent range [min, max] per horizontal axis, metres, drawn uniformly."""
    height: float = 1.0
    """Height above the floor, metres (also used for explicit boxes)."""


@dataclass(frozen=True)
class WallSpec:
    """Boundary walls standing just outside the grid border."""

    enabled: bool = True
    """Build the four walls; without them the border is open (the grid map still ends)."""
    thickness: float = 0.2
    """Wall thickness, metres; the inner faces lie on the grid border."""
    height: float = 1.0
    """Wall height above the floor, metres."""


@dataclass(frozen=True)
class ArenaSpec:
    """A rectangular arena: size, cell size, obstacles (random and/or explicit), walls."""

    size: tuple[float, float] = (50.0, 50.0)
    """Width along x and height along y, metres; each a whole number of cells."""
    cell: float = 1.0
    """Grid cell edge, metres (the paper's r_g)."""
    cylinders: CylinderSpec = field(default_factory=CylinderSpec)
    """Random cylinders."""
    boxes: BoxSpec = field(default_factory=BoxSpec)
    """Random boxes."""
    circles: tuple[tuple[float, float, float], ...] = ()
    """Explicit cylinders (cx, cy, r), world metres; added to the random ones."""
    box_list: tuple[tuple[float, float, float, float], ...] = ()
    """Explicit axis-aligned boxes (cx, cy, hx, hy), world metres; added to the random ones."""
    walls: WallSpec = field(default_factory=WallSpec)
    """Boundary walls."""
    margin: float = 0.0
    """Obstacle growth of the rasterization rule, metres (trailblaze.policy.mapping.worlds)."""
    min_free_fraction: float = 0.2
    """Smallest share of cells the largest connected free region may have."""
    max_tries: int = 50
    """Random redraws allowed before the obstacles are declared unplaceable."""

    @property
    def shape(self) -> tuple[int, int]:
        """Grid (rows, cols): cells along y and x."""
        return (int(round(self.size[1] / self.cell)), int(round(self.size[0] / self.cell)))

    def grid(self) -> GridSpec:
        """The arena's grid; origin at world (0, 0), the arena's lower-left corner."""
        rows, cols = self.shape
        return GridSpec(rows, cols, float(self.cell), (0.0, 0.0))

    def validate(self) -> None:
        """Raise ``WorldError(field, message)`` for a spec that cannot be built."""
        w, h = (float(v) for v in self.size)
        if not self.cell > 0:
            raise WorldError("cell", f"must be > 0 m, got {self.cell}")
        if not (w > 0 and h > 0):
            raise WorldError("size", f"width and height must be > 0 m, got {w} x {h}")
        for v in (w, h):
            n = v / self.cell
            if abs(n - round(n)) > 1e-6 or round(n) < 1:
                raise WorldError(
                    "size", f"{w} x {h} m is not a whole number of {self.cell} m cells"
                )
        cyl, box, wall = self.cylinders, self.boxes, self.walls
        if cyl.count < 0:
            raise WorldError("cylinders.count", f"must be >= 0, got {cyl.count}")
        lo, hi = cyl.radius
        if not (0 < lo <= hi):
            raise WorldError("cylinders.radius", f"need 0 < min <= max, got [{lo}, {hi}]")
        if cyl.count and 2 * lo >= min(w, h):
            raise WorldError(
                "cylinders.radius", f"min radius {lo} m does not fit in a {w} x {h} m arena"
            )
        if not cyl.height > 0:
            raise WorldError("cylinders.height", f"must be > 0 m, got {cyl.height}")
        if box.count < 0:
            raise WorldError("boxes.count", f"must be >= 0, got {box.count}")
        blo, bhi = box.half
        if not (0 < blo <= bhi):
            raise WorldError("boxes.half", f"need 0 < min <= max, got [{blo}, {bhi}]")
        if box.count and 2 * blo >= min(w, h):
            raise WorldError("boxes.half", f"min half-extent {blo} m does not fit the arena")
        if not box.height > 0:
            raise WorldError("boxes.height", f"must be > 0 m, got {box.height}")
        for k, c in enumerate(self.circles):
            if len(c) != 3 or not c[2] > 0:
                raise WorldError("circles", f"entry {k} must be (cx, cy, r > 0), got {c}")
            if not (0 <= c[0] <= w and 0 <= c[1] <= h):
                raise WorldError("circles", f"entry {k} centre {c[:2]} is outside the arena")
        for k, b in enumerate(self.box_list):
            if len(b) != 4 or not (b[2] > 0 and b[3] > 0):
                raise WorldError("box_list", f"entry {k} must be (cx, cy, hx > 0, hy > 0), got {b}")
            if not (0 <= b[0] <= w and 0 <= b[1] <= h):
                raise WorldError("box_list", f"entry {k} centre {b[:2]} is outside the arena")
        if wall.enabled and not (wall.thickness > 0 and wall.height > 0):
            raise WorldError(
                "walls", f"thickness and height must be > 0 m, got {wall.thickness}, {wall.height}"
            )
        if self.margin < 0:
            raise WorldError("margin", f"must be >= 0 m, got {self.margin}")
        if not (0 < self.min_free_fraction <= 1):
            raise WorldError(
                "min_free_fraction", f"must be in (0, 1], got {self.min_free_fraction}"
            )
        if self.max_tries < 1:
            raise WorldError("max_tries", f"must be >= 1, got {self.max_tries}")


class ObstacleRef(NamedTuple):
    """What a world geom is: kind 'cylinder' | 'box' | 'wall', its index and geom name."""

    kind: str
    index: int
    name: str


@dataclass(frozen=True)
class Arena:
    """A drawn arena: the spec and its ground truth (obstacles in metres + rasterized grid)."""

    spec: ArenaSpec
    world: World

    @property
    def grid(self) -> GridSpec:
        return self.world.grid

    def cell_center(self, i: int, j: int) -> np.ndarray:
        """World (x, y) of the centre of cell (i, j), metres."""
        return self.grid.cell_center(i, j)

    def world_to_cell(self, xy: np.ndarray) -> tuple[int, int]:
        """Cell (i, j) containing world point (x, y) [m] (may be outside the grid)."""
        i, j = self.grid.world_to_cell(np.asarray(xy, dtype=float)[:2])
        return int(i), int(j)

    def central_start(self) -> np.ndarray:
        """World (x, y) [m] of the free cell of the largest free region nearest the centre."""
        cells = np.argwhere(self.world.largest_region())
        centres = self.grid.cell_center(cells[:, 0], cells[:, 1])
        mid = np.asarray(self.grid.size_m) / 2 + np.asarray(self.grid.origin)
        return centres[int(np.argmin(np.linalg.norm(centres - mid, axis=1)))]

    def obstacle_refs(self) -> list[ObstacleRef]:
        """Every obstacle and wall geom the arena builds, in build order."""
        refs = [ObstacleRef("cylinder", k, f"cylinder_{k}") for k in range(len(self.world.circles))]
        refs += [ObstacleRef("box", k, f"box_{k}") for k in range(len(self.world.boxes))]
        if self.spec.walls.enabled:
            refs += [ObstacleRef("wall", k, n) for k, n in enumerate(WALL_NAMES)]
        return refs

    def world_spec(self) -> mujoco.MjSpec:
        """A fresh MjSpec of the arena (no robot): floor, obstacles, walls, a light."""
        s = self.spec
        w, h = (float(v) for v in s.size)
        spec = mujoco.MjSpec()
        spec.modelname = "trailblaze_arena"
        extent = max(w, h) + 2.0
        spec.stat.extent = extent
        spec.stat.center = [w / 2, h / 2, 0.0]
        spec.worldbody.add_light(
            name="sun", pos=[w / 2, h / 2, 10.0], dir=[0.0, 0.0, -1.0], castshadow=False
        )
        # A finite plane (half-sizes) covering the arena and the walls.
        spec.worldbody.add_geom(
            name="floor",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            pos=[w / 2, h / 2, 0.0],
            size=[w / 2 + 1.0, h / 2 + 1.0, 0.05],
            contype=C.FLOOR_CONTYPE,
            conaffinity=C.FLOOR_CONAFFINITY,
            group=FLOOR_GEOM_GROUP,
            friction=list(FLOOR_FRICTION),
            condim=3,
            rgba=list(FLOOR_RGBA),
        )
        hc = s.cylinders.height
        for k, (cx, cy, r) in enumerate(self.world.circles):
            _obstacle(
                spec,
                f"cylinder_{k}",
                mujoco.mjtGeom.mjGEOM_CYLINDER,
                [cx, cy, hc / 2],
                [r, hc / 2, 0.0],
                OBSTACLE_RGBA,
            )
        hb = s.boxes.height
        for k, (cx, cy, hx, hy) in enumerate(self.world.boxes):
            _obstacle(
                spec,
                f"box_{k}",
                mujoco.mjtGeom.mjGEOM_BOX,
                [cx, cy, hb / 2],
                [hx, hy, hb / 2],
                OBSTACLE_RGBA,
            )
        if s.walls.enabled:
            t, hw = s.walls.thickness, s.walls.height
            # Inner faces on the grid border; west/east walls span the corners.
            walls = (
                ([-t / 2, h / 2, hw / 2], [t / 2, h / 2 + t, hw / 2]),
                ([w + t / 2, h / 2, hw / 2], [t / 2, h / 2 + t, hw / 2]),
                ([w / 2, -t / 2, hw / 2], [w / 2, t / 2, hw / 2]),
                ([w / 2, h + t / 2, hw / 2], [w / 2, t / 2, hw / 2]),
            )
            for name, (pos, size) in zip(WALL_NAMES, walls, strict=True):
                _obstacle(spec, name, mujoco.mjtGeom.mjGEOM_BOX, pos, size, WALL_RGBA)
        return spec


def _obstacle(
    spec: mujoco.MjSpec,
    name: str,
    gtype: mujoco.mjtGeom,
    pos: list[float],
    size: list[float],
    rgba: tuple[float, ...],
) -> None:
    """A static world geom with the obstacle collision bits in the LiDAR's geom group."""
    spec.worldbody.add_geom(
        name=name,
        type=gtype,
        pos=[float(v) for v in pos],
        size=[float(v) for v in size],
        contype=C.OBSTACLE_CONTYPE,
        conaffinity=C.OBSTACLE_CONAFFINITY,
        group=C.WORLD_GEOM_GROUP,
        condim=3,
        friction=[0.5, 0.005, 0.0001],
        rgba=list(rgba),
    )


def build_arena(spec: ArenaSpec, rng: np.random.Generator) -> Arena:
    """Draw the arena's random obstacles from ``rng`` and rasterize the ground truth.

    A pure function of (spec, rng state). Random obstacles come from
    ``policy.mapping.worlds.generate_world``; explicit ones are added and the union is rasterized
    with ``trailblaze.policy.mapping.worlds.rasterize`` (through ``world_from_obstacles``).
    """
    spec.validate()
    grid = spec.grid()
    circles = np.asarray(spec.circles, dtype=float).reshape(-1, 3)
    boxes = np.asarray(spec.box_list, dtype=float).reshape(-1, 4)
    if spec.cylinders.count or spec.boxes.count:
        cfg = WorldConfig(
            rows=grid.rows,
            cols=grid.cols,
            resolution=grid.resolution,
            circles=spec.cylinders.count,
            radius=tuple(spec.cylinders.radius),
            boxes=spec.boxes.count,
            box_half=tuple(spec.boxes.half),
            margin=spec.margin,
            min_free_fraction=spec.min_free_fraction,
            max_tries=spec.max_tries,
        )
        drawn = generate_world(rng, cfg)
        circles = np.concatenate([circles, drawn.circles])
        boxes = np.concatenate([boxes, drawn.boxes])
    world = world_from_obstacles(grid, circles, boxes, spec.margin)
    need = max(1.0, spec.min_free_fraction * grid.rows * grid.cols)
    if np.count_nonzero(largest_free_region(world.occupied)) < need:
        raise WorldError(
            "obstacles",
            f"the obstacles leave no connected free region of {spec.min_free_fraction:.0%} "
            f"of the {grid.rows} x {grid.cols} arena; use fewer or smaller obstacles",
        )
    return Arena(spec, world)


@dataclass(frozen=True)
class WorldInfo:
    """What ``build_world`` made: the arena, the robot start and the geom-id lookups."""

    arena: Arena
    mode: RobotMode
    start_xy: tuple[float, float]
    """Robot start, world metres."""
    start_yaw: float
    """Robot start heading, radians (0 = +x, counter-clockwise)."""
    start_cell: tuple[int, int]
    obstacles: dict[int, ObstacleRef]
    """Geom id -> obstacle or wall it belongs to."""
    floor_geom: int
    prefix: str = ""
    """Name prefix of the robot's elements."""
    lidar_site: str = C.LIDAR_SITE
    """Full name of the robot's LiDAR site."""

    @property
    def obstacle_geom_ids(self) -> np.ndarray:
        return np.fromiter(self.obstacles.keys(), dtype=np.int64, count=len(self.obstacles))


def build_world(
    arena: Arena,
    mode: RobotMode = "legged",
    start_xy: tuple[float, float] | np.ndarray | None = None,
    start_yaw: float = 0.0,
    *,
    rangefinder_beams: int = 0,
    lidar_range: float = 5.0,
    prefix: str = "",
) -> tuple[mujoco.MjModel, mujoco.MjData, WorldInfo]:
    """Compile the arena with the robot at ``start_xy`` [world m] heading ``start_yaw`` [rad].

    ``start_xy`` defaults to ``arena.central_start()``. The start cell must pass
    ``policy.mapping.worlds.check_start`` (WorldError field 'start'). ``rangefinder_beams`` > 0 adds
    the (parked) rangefinder ring of ``trailblaze.sim.world.lidar.add_rangefinder_ring`` with cutoff
    ``lidar_range`` [m], needed by ``MujocoLidar(method="rangefinder")``. The robot is
    placed with ``place_robot``.
    """
    if start_xy is None:
        start_xy = arena.central_start()
    x, y = (float(v) for v in np.asarray(start_xy, dtype=float)[:2])
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(start_yaw)):
        raise WorldError("start", f"pose must be finite, got ({x}, {y}, {start_yaw})")
    cell = arena.world_to_cell((x, y))
    check_start(arena.world, cell)
    spec = arena.world_spec()
    attach_robot(spec, mode, x, y, start_yaw, prefix)
    if rangefinder_beams > 0:
        add_rangefinder_ring(spec, rangefinder_beams, lidar_range, prefix + C.LIDAR_SITE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MuJoCo warns about the empty attach prefix
        model = spec.compile()
    if rangefinder_beams > 0:  # parked until a scan asks for them (sim/world/lidar.py)
        park_rangefinders(model, ring_sensor_ids(model, prefix + C.LIDAR_SITE))
    data = mujoco.MjData(model)
    place_robot(model, data, x, y, start_yaw, prefix)
    lookup = {}
    for ref in arena.obstacle_refs():
        lookup[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, ref.name)] = ref
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    info = WorldInfo(
        arena, mode, (x, y), float(start_yaw), cell, lookup, floor, prefix, prefix + C.LIDAR_SITE
    )
    return model, data, info
