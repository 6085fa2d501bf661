"""The arena, described once: the validated model that a scenario's ``arena:`` section is and
that ``trailblaze.sim.world.arena.build_arena`` builds from.

Strict pydantic models (no unknown keys, no coercion, no NaN / infinity); every constraint a
built arena relies on is checked here, so building only fails on what depends on the random
draw (obstacles that leave no room), with the scenario field path in the error.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from trailblaze.policy.mapping.grid import GridSpec

MAX_CELLS = 1_000_000
"""Largest grid (rows x cols) a scenario may ask for; beyond it maps would not fit in memory."""
PosFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]


class StrictModel(BaseModel):
    """Strict, frozen, no unknown keys, no NaN / infinity."""

    model_config = ConfigDict(
        extra="forbid", strict=True, frozen=True, allow_inf_nan=False, use_attribute_docstrings=True
    )


def _range(lo: float, hi: float, what: str) -> None:
    if lo > hi:
        raise ValueError(f"{what}: need min <= max, got [{lo}, {hi}]")


class CylinderField(StrictModel):
    """Randomly placed vertical cylinders (the paper's circular obstacles)."""

    count: Annotated[int, Field(ge=0, le=10000)] = 0
    """Number of cylinders; centres uniform over the arena, overlaps allowed."""
    radius_m: tuple[PosFloat, PosFloat] = (1.0, 3.0)
    """Radius range [min, max], metres, drawn uniformly."""
    height_m: PosFloat = 1.0
    """Cylinder height, metres (must exceed the LiDAR mount height to be seen)."""
    snap_to_cells: bool = False
    """Centre each cylinder on a distinct, uniformly drawn cell (no cell shared with a snapped
    box); the radius must then be <= cell_size_m / 2."""

    @model_validator(mode="after")
    def _check(self) -> CylinderField:
        _range(*self.radius_m, "radius_m")
        return self


class BoxField(StrictModel):
    """Randomly placed axis-aligned boxes (the lab's LEGO blocks)."""

    count: Annotated[int, Field(ge=0, le=10000)] = 0
    """Number of boxes; centres uniform over the arena, overlaps allowed."""
    half_extent_m: tuple[PosFloat, PosFloat] = (0.25, 0.5)
    """Half-extent range [min, max] per horizontal axis, metres, drawn uniformly."""
    height_m: PosFloat = 0.5
    """Box height, metres."""
    snap_to_cells: bool = False
    """Centre each box on a distinct, uniformly drawn cell (blocks laid out on the lab's grid,
    so free cell centres keep their clearance); half extents must then be <= cell_size_m / 2."""

    @model_validator(mode="after")
    def _check(self) -> BoxField:
        _range(*self.half_extent_m, "half_extent_m")
        return self


class ExplicitObstacle(StrictModel):
    """One obstacle at a fixed place: a cylinder (radius_m) or an axis-aligned box."""

    shape: Literal["cylinder", "box"]
    """Obstacle kind."""
    center_m: tuple[float, float]
    """World (x, y) of the centre, metres; the arena spans [0, width] x [0, height]."""
    radius_m: PosFloat | None = None
    """Cylinder radius, metres (cylinders only)."""
    half_extent_m: tuple[PosFloat, PosFloat] | None = None
    """Box half extents (hx, hy), metres (boxes only). Heights: cylinders.height_m /
    boxes.height_m."""

    @model_validator(mode="after")
    def _check(self) -> ExplicitObstacle:
        if self.shape == "cylinder" and (self.radius_m is None or self.half_extent_m is not None):
            raise ValueError("a cylinder needs radius_m and no half_extent_m")
        if self.shape == "box" and (self.half_extent_m is None or self.radius_m is not None):
            raise ValueError("a box needs half_extent_m and no radius_m")
        return self

    def inside(self, size: tuple[float, float]) -> bool:
        """True when the centre lies in the [0, w] x [0, h] arena footprint."""
        return 0 <= self.center_m[0] <= size[0] and 0 <= self.center_m[1] <= size[1]


class Obstacles(StrictModel):
    """Obstacles of the arena: random cylinders, random boxes and an explicit list, combined."""

    cylinders: CylinderField = CylinderField()
    """Random cylinders."""
    boxes: BoxField = BoxField()
    """Random boxes."""
    explicit: tuple[ExplicitObstacle, ...] = ()
    """Obstacles at fixed places."""


class Walls(StrictModel):
    """Boundary walls around the arena (outside its [0, w] x [0, h] footprint)."""

    enabled: bool = True
    """Build the four boundary walls."""
    height_m: PosFloat = 1.0
    """Wall height, metres."""
    thickness_m: PosFloat = 0.2
    """Wall thickness, metres."""


class Terrain(StrictModel):
    """The ground under the arena (``trailblaze.sim.world.terrain``); flat is the plane z = 0."""

    kind: Literal["flat", "rough", "slope", "steps"] = "flat"
    """flat (the plane z = 0), rough (a heightfield of seeded noise), slope (an inclined
    plane rising along +x), steps (a raised slab across the arena)."""
    amplitude_m: Annotated[float, Field(ge=0, le=0.2)] = 0.03
    """rough: the ground height spans [0, amplitude_m], metres."""
    feature_m: Annotated[float, Field(ge=0.05, le=5)] = 0.3
    """rough: spacing of the random height samples (bilinear in between), metres."""
    angle_deg: Annotated[float, Field(ge=-20, le=20)] = 5.0
    """slope: inclination of the plane (positive: rising along +x), degrees; it passes
    through z = 0 at the arena's centre."""
    step_height_m: Annotated[float, Field(ge=0, le=0.3)] = 0.05
    """steps: height of the raised slab, metres."""
    step_x_m: tuple[float, float] | None = None
    """steps: [from, to] x of the slab across the whole arena width, metres (default: the
    arena's third quarter)."""
    body_contact: bool | None = None
    """Knees, thighs, hips and trunk collide with the ground (a ground contact ends the run
    as a fall); None: on for every kind but flat (flat keeps the feet-only floor)."""

    @model_validator(mode="after")
    def _check(self) -> Terrain:
        if self.step_x_m is not None:
            _range(*self.step_x_m, "step_x_m")
        return self

    @property
    def bodies_touch_ground(self) -> bool:
        """Whether the non-foot robot geoms collide with the ground."""
        return self.kind != "flat" if self.body_contact is None else self.body_contact


class MapSource(StrictModel):
    """A map the arena is built from (``kind: map``; ``trailblaze.sim.world.maps``): a ROS
    map_server YAML (``image``, ``resolution``, ``origin``, ``negate``, ``occupied_thresh``,
    ``free_thresh``) or a plain PGM / PNG image with ``resolution_m``."""

    file: Annotated[str, Field(min_length=1)]
    """The map: a map_server .yaml (its image relative to it) or a .pgm / .png image; a
    relative path is taken from the scenario file's folder, else the working directory."""
    wall_height_m: PosFloat = 1.0
    """Height of the wall geoms built from the occupied (and unknown) cells, metres."""
    resolution_m: PosFloat | None = None
    """A plain image only: metres per pixel (a YAML gives its own ``resolution``)."""
    origin_m: tuple[float, float] = (0.0, 0.0)
    """A plain image only: map-frame (x, y) of the image's lower-left corner, metres."""
    start_m: tuple[float, float] | None = None
    """The start, map-frame (x, y) metres (ROS convention: the frame of the YAML's
    ``origin``); None: the scenario's ``start`` (a cell, or random)."""


class Furniture(StrictModel):
    """Tables and chairs in the rooms (``kind: indoor``): thin legs the LiDAR may miss between
    beams, tops above the scan plane (the robot walks under a table, not through its legs)."""

    tables_per_room: tuple[Annotated[int, Field(ge=0, le=20)],
                           Annotated[int, Field(ge=0, le=20)]] = (0, 0)
    """[min, max] tables per room, drawn uniformly (0, 0: none)."""
    chairs_per_table: Annotated[int, Field(ge=0, le=6)] = 2
    """Chairs beside each table."""
    leg_radius_m: Annotated[float, Field(ge=0.005, le=0.1)] = 0.015
    """Radius of every table and chair leg, metres (2-3 cm legs: 0.01-0.015)."""
    table_height_m: Annotated[float, Field(ge=0.3, le=1.5)] = 0.72
    """Height of a table's top, metres (above the LiDAR's scan plane, 0.385 m on the Go1)."""
    seat_height_m: Annotated[float, Field(ge=0.2, le=1.0)] = 0.45
    """Height of a chair's seat, metres."""

    @model_validator(mode="after")
    def _check(self) -> Furniture:
        _range(*self.tables_per_room, "tables_per_room")
        return self


class Dark(StrictModel):
    """Dark surfaces (``kind: indoor``): walls a LiDAR sees only from near, and whose
    dropouts come by surface (``trailblaze.sim.world.surfaces``)."""

    fraction: Annotated[float, Field(ge=0, le=1)] = 0.0
    """Share of the wall segments that are dark (0: none)."""
    range_m: Annotated[float, Field(gt=0, le=100)] = 2.0
    """Farthest return a dark surface gives, metres (beyond: no return)."""
    dropout: Annotated[float, Field(ge=0, lt=1)] = 0.3
    """Probability, per scan and per dark surface hit, that all its beams give no return."""


class Dropoff(StrictModel):
    """Holes in the floor (``kind: indoor``; ``trailblaze.sim.world.dropoff``): stair-wells a
    2-D LiDAR cannot see (its beams pass over them); legged, falling in is a real fall."""

    enabled: bool = False
    """Cut the holes (off: a solid floor, and nothing drawn)."""
    count: Annotated[int, Field(ge=1, le=10)] = 1
    """Number of holes, one per drawn room."""
    size_m: tuple[PosFloat, PosFloat] = (1.0, 1.5)
    """[min, max] side of each square hole, metres (rounded to whole cells, at least one)."""
    depth_m: Annotated[float, Field(gt=0, le=5)] = 1.0
    """How far below the floor the lower level lies, metres."""
    marked: bool = True
    """The deployment map marks the holes (a keepout layer the robot is given at the start,
    as a drop-off must be on a real robot with a 2-D LiDAR); false: the robot knows nothing
    of them."""

    @model_validator(mode="after")
    def _check(self) -> Dropoff:
        _range(*self.size_m, "size_m")
        return self


class Indoor(StrictModel):
    """A generated building (``kind: indoor``; ``trailblaze.sim.world.indoor``): a corridor
    along x with rooms on both sides, each with a door onto it; walls one cell thick on the
    cells, so the grid is exact. Every hazard is off unless set."""

    corridor_m: Annotated[float, Field(gt=0, le=20)] = 2.0
    """Corridor width, metres (rounded to whole cells)."""
    room_m: tuple[PosFloat, PosFloat] = (3.0, 5.0)
    """[min, max] room width along x, metres, drawn uniformly (rounded to whole cells)."""
    wall_height_m: PosFloat = 1.0
    """Height of every wall, metres."""
    door_m: PosFloat = 1.5
    """Width of a passable door, metres (rounded to whole cells; the Go1's 0.9 m footprint
    needs 3 cells of 0.5 m: from a cell centre, 0.75 m to either jamb)."""
    narrow_doors: Annotated[float, Field(ge=0, le=1)] = 0.0
    """Share of the rooms whose door is one cell wide: the LiDAR sees through it, the body
    does not fit (those rooms are seen only through the door)."""
    furniture: Furniture = Furniture()
    """Tables and chairs."""
    glass_panels: Annotated[int, Field(ge=0, le=100)] = 0
    """Stretches of room wall that are glass (no LiDAR return: the robot takes them for
    free space), each 1-3 cells of a room's corridor wall beside its door."""
    dark: Dark = Dark()
    """Dark walls."""
    low_obstacles: Annotated[int, Field(ge=0, le=200)] = 0
    """Boxes under the LiDAR's scan plane (never seen), one per drawn free room cell."""
    low_height_m: Annotated[float, Field(gt=0, le=1)] = 0.12
    """Height of the low obstacles, metres."""
    dropoff: Dropoff = Dropoff()
    """Holes in the floor (off by default)."""

    @model_validator(mode="after")
    def _check(self) -> Indoor:
        _range(*self.room_m, "room_m")
        return self


class People(StrictModel):
    """Walking people (``trailblaze.sim.world.people``): seen only through the LiDAR; a
    contact with one counts in the summary's ``people_collisions``."""

    count: Annotated[int, Field(ge=0, le=50)] = 0
    """Number of people (0: none)."""
    speed_mps: tuple[PosFloat, PosFloat] = (0.5, 1.4)
    """[min, max] walking speed, m/s, drawn per leg of a route."""
    pause_s: tuple[NonNegFloat, NonNegFloat] = (0.5, 3.0)
    """[min, max] standing time at each end of a leg, seconds."""
    radius_m: Annotated[float, Field(ge=0.1, le=0.5)] = 0.2
    """Body radius, metres."""
    height_m: Annotated[float, Field(ge=0.5, le=2.5)] = 1.7
    """Body height, metres."""

    @model_validator(mode="after")
    def _check(self) -> People:
        _range(*self.speed_mps, "speed_mps")
        _range(*self.pause_s, "pause_s")
        return self


class ArenaSpec(StrictModel):
    """The arena: a w x h metre rectangle with its corner at the world origin, cut into cells."""

    size_m: tuple[PosFloat, PosFloat] = (8.0, 8.0)
    """[width along x, height along y], metres; each a whole number of cells."""
    cell_size_m: Annotated[float, Field(gt=0, le=10)] = 1.0
    """Grid resolution r_g, metres."""
    obstacles: Obstacles = Obstacles()
    """Obstacles."""
    walls: Walls = Walls()
    """Boundary walls."""
    min_free_fraction: Annotated[float, Field(gt=0, le=1)] = 0.2
    """Random draws whose largest connected free region is below this share are redrawn."""
    connected_free: bool = False
    """Redraw (up to 50 times) a random draw that walls free cells off from the rest (a cell
    boxed in by obstacles and the arena's edge: no robot reaches it, and no LiDAR sees it past
    0.5 m boxes), so that every free cell the coverage counts can be explored."""
    terrain: Terrain = Terrain()
    """The ground (flat by default)."""
    kind: Literal["forest", "map", "indoor"] = "forest"
    """forest: the random and explicit obstacles of ``obstacles`` (the paper's forest, the
    lab's blocks); map: walls from a map file (``map``; the arena's size comes from it);
    indoor: a generated building (``indoor``) of ``size_m``, drawn from the seed."""
    map: MapSource | None = None
    """The map of ``kind: map``."""
    indoor: Indoor = Indoor()
    """The building of ``kind: indoor``."""
    people: People = People()
    """Walking people (any kind; none by default)."""

    @model_validator(mode="after")
    def _check(self) -> ArenaSpec:
        if (self.kind == "map") != (self.map is not None):
            raise ValueError("map: needed by kind map and only by it" if self.kind == "map"
                             else f"map: only for kind map, got kind {self.kind!r}")
        if self.kind != "forest":
            self._check_built()
        if self.kind == "map":
            return self
        for axis, v in zip(("width", "height"), self.size_m, strict=True):
            n = v / self.cell_size_m
            if abs(n - round(n)) > 1e-6 or round(n) < 1:
                raise ValueError(
                    f"size_m: {axis} {v} m is not a whole number of {self.cell_size_m} m cells"
                )
        rows, cols = self.shape
        if rows * cols > MAX_CELLS:
            raise ValueError(f"size_m: {rows} x {cols} cells; at most {MAX_CELLS} cells (memory)")
        cy, bx = self.obstacles.cylinders, self.obstacles.boxes
        w, h = self.size_m
        for what, field, f in (("cylinders", "radius_m", cy), ("boxes", "half_extent_m", bx)):
            lo, top = getattr(f, field)
            if f.snap_to_cells and top > self.cell_size_m / 2 + 1e-9:
                raise ValueError(
                    f"obstacles.{what}.{field}: with snap_to_cells the max must be <= "
                    f"cell_size_m / 2 = {self.cell_size_m / 2}, got {top}"
                )
            if f.count and not f.snap_to_cells and 2 * lo >= min(w, h):
                raise ValueError(f"obstacles.{what}.{field}: the min {lo} m does not fit in "
                                 f"the {w} x {h} m arena")
        snapped = cy.count * cy.snap_to_cells + bx.count * bx.snap_to_cells
        if snapped > rows * cols:
            raise ValueError(
                f"obstacles: snap_to_cells puts at most one obstacle per cell "
                f"({rows * cols} cells), got {snapped}"
            )
        sx = self.terrain.step_x_m
        if sx is not None and not (0 <= sx[0] and sx[1] <= w):
            raise ValueError(f"terrain.step_x_m: {list(sx)} must lie in [0, {w}]")
        for k, ob in enumerate(self.obstacles.explicit):
            if not ob.inside(self.size_m):
                raise ValueError(
                    f"obstacles.explicit.{k}.center_m: {list(ob.center_m)} is outside the "
                    f"{w} x {h} m arena"
                )
        return self

    def _check_built(self) -> None:
        """A map or indoor arena: what it cannot combine with."""
        ob = self.obstacles
        if ob.cylinders.count or ob.boxes.count or ob.explicit:
            raise ValueError(f"obstacles: only for kind forest; kind {self.kind!r} builds "
                             "its own (leave obstacles out)")
        if self.terrain.kind != "flat":
            raise ValueError(f"terrain.kind: kind {self.kind!r} needs flat ground, got "
                             f"{self.terrain.kind!r}")
        if self.kind == "indoor":
            rows, cols = (round(v / self.cell_size_m) for v in self.size_m[::-1])
            c = self.cell_size_m
            room = max(2, round(self.indoor.room_m[0] / c))
            need, need_x = 4 + round(self.indoor.corridor_m / c) + room, 2 + room
            if rows < need or cols < need_x:
                raise ValueError(
                    f"size_m: {list(self.size_m)} m is too small for a corridor of "
                    f"{self.indoor.corridor_m} m and rooms of {self.indoor.room_m[0]} m inside "
                    f"the outer walls (at least {need_x} x {need} cells of {c} m)")
            if round(self.indoor.door_m / c) < 1:
                raise ValueError(f"indoor.door_m: {self.indoor.door_m} m is under one "
                                 f"{c} m cell")

    @property
    def shape(self) -> tuple[int, int]:
        """(rows along y, cols along x) of the grid."""
        return (round(self.size_m[1] / self.cell_size_m), round(self.size_m[0] / self.cell_size_m))

    def grid(self) -> GridSpec:
        """The arena's grid; origin at world (0, 0), the arena's lower-left corner."""
        rows, cols = self.shape
        return GridSpec(rows, cols, float(self.cell_size_m), (0.0, 0.0))
