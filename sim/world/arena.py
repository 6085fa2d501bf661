"""MuJoCo arenas: floor, boundary walls and cylinder/box obstacles built with MjSpec from the
arena's one description, ``trailblaze.sim.world.spec.ArenaSpec`` (a scenario's ``arena:``).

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

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import mujoco
import numpy as np

from trailblaze.policy.mapping.grid import GridSpec
from trailblaze.policy.mapping.worlds import (
    World,
    WorldConfig,
    WorldError,
    generate_world,
    largest_free_region,
    world_from_obstacles,
)
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.world.dropoff import add_floor
from trailblaze.sim.world.indoor import GLASS_GEOM_GROUP, MATERIAL_RGBA, building_world
from trailblaze.sim.world.maps import map_world
from trailblaze.sim.world.people import add_people
from trailblaze.sim.world.spec import ArenaSpec
from trailblaze.sim.world.terrain import FLOOR_GEOM_GROUP, Ground, draw_ground

__all__ = ["FLOOR_GEOM_GROUP", "Arena", "build_arena", "wall_boxes"]
FLOOR_FRICTION: tuple[float, float, float] = (1.0, 0.02, 0.01)
"""Sliding, torsional, rolling friction of the floor (the feet use their own by priority)."""
OBSTACLE_RGBA: tuple[float, float, float, float] = (0.55, 0.45, 0.35, 1.0)
WALL_RGBA: tuple[float, float, float, float] = (0.6, 0.6, 0.65, 1.0)
FLOOR_RGBA: tuple[float, float, float, float] = (0.85, 0.85, 0.8, 1.0)
WALL_NAMES: tuple[str, str, str, str] = ("wall_west", "wall_east", "wall_south", "wall_north")
_EPS = 1e-9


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
    ground: Ground | None = None
    """The drawn ground (None: flat, the plane z = 0)."""
    box_z: np.ndarray | None = None
    """(n, 2) bottom and top z of each ``world.boxes`` row, metres (None: each stands on
    the ground, ``obstacles.boxes.height_m`` tall): map walls, indoor parts."""
    offset_m: tuple[float, float] = (0.0, 0.0)
    """Where the arena's lower-left corner (world (0, 0)) lies in the map's own frame
    (``kind: map``; map = world + offset), metres."""
    start_cell: tuple[int, int] | None = None
    """A start the arena itself gives (``arena.map.start_m``); None: the scenario's."""
    circle_z: np.ndarray | None = None
    """(n, 2) bottom and top z of each ``world.circles`` row (indoor furniture legs); None:
    each stands on the ground, ``obstacles.cylinders.height_m`` tall."""
    tops: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    """(k, 6) centre xyz + half sizes of geoms above the ground truth's plane (table tops,
    chair seats): obstacles to the body, not cells of the grid; geoms ``top_{k}``."""
    materials: tuple[str, ...] = ()
    """Per ``world.boxes`` row: matte, dark or glass (empty: all matte)."""
    box_kinds: tuple[str, ...] = ()
    """Per ``world.boxes`` row, what it is (indoor: wall, glass, low; empty: box)."""
    holes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    """(h, 4) cx, cy, hx, hy of the floor's holes (``indoor.dropoff``; ``sim/world/dropoff``)."""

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
        refs += [ObstacleRef("furniture", k, f"top_{k}") for k in range(len(self.tops))]
        if self.spec.walls.enabled:
            refs += [ObstacleRef("wall", k, n) for k, n in enumerate(WALL_NAMES)]
        return refs

    def world_spec(self) -> mujoco.MjSpec:
        """A fresh MjSpec of the arena (no robot): floor, obstacles, walls, a light."""
        s = self.spec
        w, h = (float(v) for v in s.size_m)
        spec = mujoco.MjSpec()
        spec.modelname = "trailblaze_arena"
        extent = max(w, h) + 2.0
        spec.stat.extent = extent
        spec.stat.center = [w / 2, h / 2, 0.0]
        spec.worldbody.add_light(
            name="sun", pos=[w / 2, h / 2, 10.0], dir=[0.0, 0.0, -1.0], castshadow=False
        )
        if self.ground is not None and self.ground.kind != "flat":
            self.ground.add_to(spec, FLOOR_FRICTION, FLOOR_RGBA)
        elif len(self.holes):  # floor boxes around the holes over a lower floor
            add_floor(spec, (w, h), float(s.cell_size_m), self.holes, s.indoor.dropoff.depth_m,
                      FLOOR_FRICTION, FLOOR_RGBA)
        else:  # a finite plane (half-sizes) covering the arena and the walls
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
        cyls, boxes, walls = self.placed()
        for k, (cx, cy, r, cz, hz) in enumerate(cyls.tolist()):
            _obstacle(spec, f"cylinder_{k}", mujoco.mjtGeom.mjGEOM_CYLINDER, [cx, cy, cz],
                      [r, hz, 0.0], OBSTACLE_RGBA)
        for k, box in enumerate(boxes.tolist()):
            mat = self.materials[k] if self.materials else ""  # forest boxes: as before
            _obstacle(spec, f"box_{k}", mujoco.mjtGeom.mjGEOM_BOX, box[:3], box[3:],
                      MATERIAL_RGBA.get(mat, OBSTACLE_RGBA),
                      GLASS_GEOM_GROUP if mat == "glass" else C.WORLD_GEOM_GROUP)
        for k, box in enumerate(self.tops.tolist()):
            _obstacle(spec, f"top_{k}", mujoco.mjtGeom.mjGEOM_BOX, box[:3], box[3:],
                      OBSTACLE_RGBA)
        if walls is not None:
            for name, box in zip(WALL_NAMES, walls, strict=True):
                _obstacle(spec, name, mujoco.mjtGeom.mjGEOM_BOX, box[:3], box[3:], WALL_RGBA)
        ppl = s.people
        if ppl.count:
            add_people(spec, ppl.count, ppl.radius_m, ppl.height_m)
        return spec

    def placed(self) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Where the obstacles and walls stand, as the model builds them (and the recording
        draws them): cylinders (n, 5) x, y, radius, centre z, half height; boxes (n, 6) and
        walls (4, 6) or None: centre xyz + half sizes. On uneven ground an obstacle reaches
        down to the lowest ground and its top is its height above the ground under its centre;
        a wall stands from the lowest ground to its height above the highest."""
        s = self.spec
        hc, hb = s.obstacles.cylinders.height_m, s.obstacles.boxes.height_m
        cyls = np.array([[cx, cy, r, *self._on_ground(cx, cy, hc)]
                         for cx, cy, r in self.world.circles], dtype=float).reshape(-1, 5)
        if self.circle_z is not None:
            cyls[:, 3], cyls[:, 4] = self.circle_z.mean(axis=1), np.ptp(self.circle_z, axis=1) / 2
        boxes = np.array([[cx, cy, 0.0, hx, hy, 0.0] for cx, cy, hx, hy in self.world.boxes],
                         dtype=float).reshape(-1, 6)
        for b in boxes:
            b[2], b[5] = self._on_ground(b[0], b[1], hb)
        if self.box_z is not None:  # flat ground only (spec: a built arena needs it)
            lo, top = self.box_z[:, 0], self.box_z[:, 1]
            boxes[:, 2], boxes[:, 5] = (lo + top) / 2, (top - lo) / 2
        walls = wall_boxes(s)
        if walls is not None:
            lo, top = self.ground.z_range() if self.ground is not None else (0.0, 0.0)
            if lo or top:  # the wall stands from the lowest ground to its height above the top
                walls[:, 2], walls[:, 5] = ((lo + top + walls[:, 5] * 2) / 2,
                                            (top - lo + walls[:, 5] * 2) / 2)
        return cyls, boxes, walls

    def _on_ground(self, cx: float, cy: float, height: float) -> tuple[float, float]:
        """(centre z, half height) of an obstacle of ``height`` standing on the ground at
        (cx, cy): its base reaches down to the lowest ground, its top is ``height`` above the
        ground there."""
        if self.ground is None or self.ground.kind == "flat":
            return height / 2, height / 2
        lo = self.ground.z_range()[0]
        top = self.ground.height_at(cx, cy) + height
        return (lo + top) / 2, (top - lo) / 2


def _obstacle(
    spec: mujoco.MjSpec,
    name: str,
    gtype: mujoco.mjtGeom,
    pos: list[float],
    size: list[float],
    rgba: tuple[float, ...],
    group: int = C.WORLD_GEOM_GROUP,
) -> None:
    """A static world geom with the obstacle collision bits in the LiDAR's geom group (glass:
    ``group`` outside it)."""
    spec.worldbody.add_geom(
        name=name,
        type=gtype,
        pos=[float(v) for v in pos],
        size=[float(v) for v in size],
        contype=C.OBSTACLE_CONTYPE,
        conaffinity=C.OBSTACLE_CONAFFINITY,
        group=group,
        condim=3,
        friction=[0.5, 0.005, 0.0001],
        rgba=list(rgba),
    )


def _draw_world(spec: ArenaSpec, grid: Any, rng: np.random.Generator, max_tries: int
                ) -> World:
    """One draw of the arena's obstacles (``build_arena``'s order) rasterized."""
    ob = spec.obstacles
    circles = [(e.center_m[0], e.center_m[1], float(e.radius_m or 0.0))
               for e in ob.explicit if e.shape == "cylinder"]
    boxes = [(e.center_m[0], e.center_m[1], *(e.half_extent_m or (0.0, 0.0)))
             for e in ob.explicit if e.shape == "box"]
    k_cyl = ob.cylinders.count if ob.cylinders.snap_to_cells else 0
    k_box = ob.boxes.count if ob.boxes.snap_to_cells else 0
    if k_cyl + k_box:
        flat = rng.choice(grid.rows * grid.cols, size=k_cyl + k_box, replace=False)
        cx = (flat % grid.cols + 0.5) * spec.cell_size_m
        cy = (flat // grid.cols + 0.5) * spec.cell_size_m
        r = rng.uniform(*ob.cylinders.radius_m, size=k_cyl)
        half = rng.uniform(*ob.boxes.half_extent_m, size=(k_box, 2))
        circles += [(float(x), float(y), float(v))
                    for x, y, v in zip(cx[:k_cyl], cy[:k_cyl], r, strict=True)]
        boxes += [(float(x), float(y), float(h[0]), float(h[1]))
                  for x, y, h in zip(cx[k_cyl:], cy[k_cyl:], half, strict=True)]
    circles_a = np.asarray(circles, dtype=float).reshape(-1, 3)
    boxes_a = np.asarray(boxes, dtype=float).reshape(-1, 4)
    n_cyl, n_box = ob.cylinders.count - k_cyl, ob.boxes.count - k_box
    if n_cyl or n_box:
        cfg = WorldConfig(
            rows=grid.rows, cols=grid.cols, resolution=grid.resolution,
            circles=n_cyl, radius=tuple(ob.cylinders.radius_m),
            boxes=n_box, box_half=tuple(ob.boxes.half_extent_m),
            min_free_fraction=spec.min_free_fraction, max_tries=max_tries,
        )
        try:
            drawn = generate_world(rng, cfg)
        except WorldError as err:
            raise WorldError("arena.obstacles", err.message) from None
        circles_a = np.concatenate([circles_a, drawn.circles])
        boxes_a = np.concatenate([boxes_a, drawn.boxes])
    return world_from_obstacles(grid, circles_a, boxes_a)


def build_arena(spec: ArenaSpec, rng: np.random.Generator, *, max_tries: int = 50,
                ground_rng: np.random.Generator | None = None, base: Path | None = None
                ) -> Arena:
    """Draw the arena's random obstacles from ``rng`` and rasterize the ground truth.

    A pure function of (spec, rng state). Cell-snapped obstacles are drawn first (distinct
    cells, jointly, then their sizes; cylinders first), then the free-standing random ones
    by ``policy.mapping.worlds.generate_world`` (up to ``max_tries`` redraws; the ground's
    noise comes from ``ground_rng``, a stream of its own); explicit ones
    come first in each list and the union is rasterized with the centre rule. Raises
    ``WorldError`` with a scenario field path (``arena.obstacles``) when they leave no room.
    ``connected_free``: a draw that walls free cells off from the rest is drawn again.
    ``kind: map`` builds from the map file instead (``base``: the scenario file's folder,
    where a relative map path is looked up first).
    """
    if spec.kind == "map":
        return _map_arena(spec, base)
    if spec.kind == "indoor":
        return _indoor_arena(spec, rng)
    grid = spec.grid()
    world, tries = _draw_world(spec, grid, rng, max_tries), 1
    while spec.connected_free and (np.count_nonzero(largest_free_region(world.occupied))
                                   < world.n_free):  # a free cell walled off: redraw
        if tries >= max_tries:
            raise WorldError("arena.connected_free", f"no draw of {max_tries} left every free "
                             "cell connected; use fewer obstacles or connected_free: false")
        world, tries = _draw_world(spec, grid, rng, max_tries), tries + 1
    need = max(1.0, spec.min_free_fraction * grid.rows * grid.cols)
    if np.count_nonzero(largest_free_region(world.occupied)) < need:
        raise WorldError(
            "arena.obstacles",
            f"the obstacles leave no connected free region of {spec.min_free_fraction:.0%} "
            f"of the {grid.rows} x {grid.cols} arena; use fewer or smaller obstacles",
        )
    ground = None if spec.terrain.kind == "flat" else draw_ground(spec.terrain, spec.size_m,
                                                                  ground_rng)
    return Arena(spec, world, ground)


def _map_arena(spec: ArenaSpec, base: Path | None) -> Arena:
    """The arena of a map file (``maps.map_world``): merged wall boxes, size from the map."""
    sized, world, box_z, offset, start = map_world(spec, base)
    return Arena(sized, world, None, box_z, offset, start)


def _indoor_arena(spec: ArenaSpec, rng: np.random.Generator) -> Arena:
    """A generated building (``indoor.building_world``) on the arena's grid."""
    b, world = building_world(spec, rng)
    return Arena(spec, world, None, b.box_z, circle_z=b.circle_z, tops=b.tops,
                 materials=tuple(b.materials), box_kinds=tuple(b.kinds), holes=b.holes)


def wall_boxes(spec: ArenaSpec) -> np.ndarray | None:
    """(4, 6) centre + half sizes of the walls (``WALL_NAMES`` order), None without walls.

    Inner faces on the grid border; the west and east walls span the corners.
    """
    if not spec.walls.enabled:
        return None
    w, h = (float(v) for v in spec.size_m)
    t, hw = spec.walls.thickness_m, spec.walls.height_m
    return np.array([
        [-t / 2, h / 2, hw / 2, t / 2, h / 2 + t, hw / 2],
        [w + t / 2, h / 2, hw / 2, t / 2, h / 2 + t, hw / 2],
        [w / 2, -t / 2, hw / 2, w / 2, t / 2, hw / 2],
        [w / 2, h + t / 2, hw / 2, w / 2, t / 2, hw / 2],
    ])
