"""Generated buildings (``arena.kind: indoor``): a corridor along x with rooms on both sides.

Drawn from the arena's random stream, on the arena's cells (``arena.indoor``, docs/WORLDS.md):

* **Walls** are whole cells (one cell thick), merged into few boxes (``maps.merge_cells``),
  so the rasterized ground truth is exactly the wall cells; the outer walls are the grid's
  border cells (so a start's footprint check sees them). The corridor runs the building's
  whole width; the rooms on each side are ``room_m`` wide (the last takes the remainder),
  split by one-cell walls; the corridor lies in the middle, a cell up or down at random.
* **Doors**: one per room in its corridor wall, ``door_m`` wide, at a random place along the
  room; with probability ``narrow_doors`` one cell instead (the LiDAR sees in, the body does
  not fit through).
* **Glass** (``glass_panels``): 1-3 cells of a room's corridor wall beside its door become a
  2 cm glass pane on the cells' centre line (it rasterizes to those cells), in geom group
  ``GLASS_GEOM_GROUP``, which the LiDAR's rays never test: no return, as from real glass.
* **Dark** walls (``dark.fraction`` of the wall boxes): material ``dark``, which
  ``trailblaze.sim.world.surfaces`` turns into a shorter range and dropouts by surface.
* **Furniture**: tables (1.2 x 0.7 m, either way round) with four legs of ``leg_radius_m``
  and a top at ``table_height_m``, chairs (0.42 m) beside them with a seat at
  ``seat_height_m``; the legs are the ground truth's circles (thin: they seldom hold a cell
  centre), the tops and seats extra geoms above the scan plane.
* **Low obstacles**: 0.4 m boxes ``low_height_m`` tall centred on room cells, under the scan
  plane, so never seen.
* **Drop-offs** (``dropoff``): square holes of whole room cells (``sim/world/dropoff.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from trailblaze.policy.mapping.worlds import (
    World,
    WorldError,
    largest_free_region,
    world_from_obstacles,
)
from trailblaze.sim.world.dropoff import draw_holes, hole_cells
from trailblaze.sim.world.maps import merge_cells
from trailblaze.sim.world.spec import ArenaSpec

MATERIAL_RGBA: dict[str, tuple[float, float, float, float]] = {
    "matte": (0.7, 0.68, 0.62, 1.0), "dark": (0.12, 0.12, 0.14, 1.0),
    "glass": (0.55, 0.75, 0.9, 0.35)}
"""Colours of the indoor materials (``Arena.materials``)."""
GLASS_GEOM_GROUP = 4
"""Geom group of glass: not among the groups the LiDAR casts against (0, and 1 when tilted)."""
GLASS_HALF_THICKNESS_M = 0.01
TABLE_M = (1.2, 0.7)
CHAIR_M = 0.42
TOP_HALF_THICKNESS_M = 0.015
LOW_HALF_M = 0.2


@dataclass
class Building:
    """What ``draw_building`` made, world metres (lower-left arena corner at (0, 0))."""

    boxes: np.ndarray
    """(n, 4) cx, cy, hx, hy: walls, glass panes, low obstacles (the truth's boxes)."""
    box_z: np.ndarray
    """(n, 2) bottom, top z of each box."""
    materials: list[str]
    """Per box: matte, dark or glass."""
    kinds: list[str]
    """Per box: wall, glass or low."""
    circles: np.ndarray
    """(m, 3) cx, cy, r: furniture legs."""
    circle_z: np.ndarray
    """(m, 2) bottom, top z of each leg."""
    tops: np.ndarray
    """(k, 6) centre xyz + half sizes: table tops and chair seats."""
    rooms: list[tuple[int, int, int, int]] = field(default_factory=list)
    """Room interiors (i0, j0, i1, j1), cells, half-open."""
    doors: list[tuple[int, int, int]] = field(default_factory=list)
    """(wall row i, first column j, width in cells) of each door."""
    holes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    """(h, 4) cx, cy, hx, hy of the drop-offs (``dropoff``): whole cells, occupied in the truth."""


def _split(n: int, lo: int, hi: int, rng: np.random.Generator) -> list[tuple[int, int]]:
    """Room column spans [j0, j1) over n columns, one-cell walls between them."""
    spans, j = [], 0
    while j < n:
        w = int(rng.integers(lo, hi + 1))
        if n - (j + w) < lo + 1:  # the remainder cannot hold a room: take it
            w = n - j
        spans.append((j, j + w))
        j += w + 1
    return spans


def draw_building(spec: ArenaSpec, rng: np.random.Generator) -> Building:
    """The building of ``spec.indoor`` on ``spec``'s grid, drawn from ``rng``."""
    ind, c = spec.indoor, float(spec.cell_size_m)
    full_rows, full_cols = spec.shape
    rows, cols = full_rows - 2, full_cols - 2  # inside the outer walls' ring of cells
    k = max(1, round(ind.corridor_m / c))
    lo = max(2, round(ind.room_m[0] / c))
    hi = max(lo, round(ind.room_m[1] / c))
    door_w = max(1, round(ind.door_m / c))
    wall = np.zeros((rows, cols), dtype=bool)
    avail = rows - k
    if avail >= 2 * (lo + 1):  # rooms on both sides
        below = (avail - 2) // 2 + int(rng.integers(-1, 2)) * (avail - 2 >= 2 * lo + 2)
        below = int(np.clip(below, lo, avail - 2 - lo))
        sides = [(0, below, below), (below + 1 + k + 1, rows, below + 1 + k)]
    else:  # one side: rooms below, corridor along the top
        sides = [(0, avail - 1, avail - 1)]
    rooms: list[tuple[int, int, int, int]] = []
    doors: list[tuple[int, int, int]] = []
    for i0, i1, wall_row in sides:
        wall[wall_row, :] = True
        for j0, j1 in _split(cols, lo, hi, rng):
            if j1 < cols:
                wall[i0:i1, j1] = True  # the dividing wall east of the room
            rooms.append((i0, j0, i1, j1))
            w = 1 if rng.random() < ind.narrow_doors else min(door_w, j1 - j0)
            jd = int(rng.integers(j0, j1 - w + 1))
            wall[wall_row, jd:jd + w] = False
            doors.append((wall_row, jd, w))
    glass = np.zeros_like(wall)
    if ind.glass_panels:
        order = rng.permutation(len(rooms))[:ind.glass_panels]
        for r in order:
            (_, j0, _, j1), (wr, jd, w) = rooms[r], doors[r]
            cand = [j for j in range(j0, j1) if wall[wr, j] and abs(j - jd) > 0
                    and not jd <= j < jd + w]
            if not cand:
                continue
            n = int(rng.integers(1, 4))
            start = cand[int(rng.integers(len(cand)))]
            for j in range(start, start + n):
                if j in cand:
                    glass[wr, j], wall[wr, j] = True, False
    ring = np.ones((full_rows, full_cols), dtype=bool)
    ring[1:-1, 1:-1] = wall
    wall = ring
    glass = np.pad(glass, 1)
    rooms = [(i0 + 1, j0 + 1, i1 + 1, j1 + 1) for i0, j0, i1, j1 in rooms]
    doors = [(wr + 1, jd + 1, w) for wr, jd, w in doors]
    boxes, box_z, materials, kinds = [], [], [], []
    for i0, j0, i1, j1 in merge_cells(wall):
        boxes.append([(j0 + j1) * c / 2, (i0 + i1) * c / 2, (j1 - j0) * c / 2, (i1 - i0) * c / 2])
        box_z.append([0.0, ind.wall_height_m])
        materials.append("dark" if rng.random() < ind.dark.fraction else "matte")
        kinds.append("wall")
    for i0, j0, i1, j1 in merge_cells(glass):
        hx = (j1 - j0) * c / 2 if i1 - i0 == 1 else GLASS_HALF_THICKNESS_M
        hy = GLASS_HALF_THICKNESS_M if i1 - i0 == 1 else (i1 - i0) * c / 2
        boxes.append([(j0 + j1) * c / 2, (i0 + i1) * c / 2, hx, hy])
        box_z.append([0.0, ind.wall_height_m])
        materials.append("glass")
        kinds.append("glass")
    circles, circle_z, tops = _furniture(spec, rooms, doors, rng)
    near_door = np.zeros_like(wall)
    for wr, jd, w in doors:
        near_door[max(0, wr - 2):wr + 3, max(0, jd - 1):jd + w + 1] = True
    cells = [(i, j) for i0, j0, i1, j1 in rooms for i in range(i0, i1) for j in range(j0, j1)
             if not near_door[i, j]]
    if ind.low_obstacles and cells:
        pick = rng.choice(len(cells), size=min(ind.low_obstacles, len(cells)), replace=False)
        for p in np.sort(pick):
            i, j = cells[int(p)]
            boxes.append([(j + 0.5) * c, (i + 0.5) * c, LOW_HALF_M * min(1.0, c / 0.5),
                          LOW_HALF_M * min(1.0, c / 0.5)])
            box_z.append([0.0, ind.low_height_m])
            materials.append("matte")
            kinds.append("low")
    b = Building(np.asarray(boxes, float).reshape(-1, 4),
                 np.asarray(box_z, float).reshape(-1, 2), materials, kinds, circles,
                 circle_z, tops, rooms, doors)
    if ind.dropoff.enabled:  # drawn last: a building without them draws as before
        b.holes = draw_holes(spec, b, near_door, rng)
    return b


def _furniture(spec: ArenaSpec, rooms: list[tuple[int, int, int, int]],
               doors: list[tuple[int, int, int]], rng: np.random.Generator
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Legs (m, 3), their z spans (m, 2) and the tops / seats (k, 6) of the rooms' tables."""
    f, c = spec.indoor.furniture, float(spec.cell_size_m)
    legs: list[list[float]] = []
    legs_z: list[list[float]] = []
    tops: list[list[float]] = []
    lo, hi = f.tables_per_room
    if hi == 0:
        return np.zeros((0, 3)), np.zeros((0, 2)), np.zeros((0, 6))
    r, inset = f.leg_radius_m, 0.04
    for (i0, j0, i1, j1), (wr, jd, w) in zip(rooms, doors, strict=True):
        x0, x1, y0, y1 = j0 * c + 0.1, j1 * c - 0.1, i0 * c + 0.1, i1 * c - 0.1
        door_xy = np.array([(jd + w / 2) * c, (wr + 0.5) * c])
        for _ in range(int(rng.integers(lo, hi + 1))):
            tw, td = TABLE_M if rng.random() < 0.5 else TABLE_M[::-1]
            if x1 - x0 < tw + 2 * CHAIR_M or y1 - y0 < td + 2 * CHAIR_M:
                continue
            cx = float(rng.uniform(x0 + tw / 2 + CHAIR_M, x1 - tw / 2 - CHAIR_M))
            cy = float(rng.uniform(y0 + td / 2 + CHAIR_M, y1 - td / 2 - CHAIR_M))
            if np.hypot(cx - door_xy[0], cy - door_xy[1]) < 1.2 + max(tw, td) / 2:
                continue  # keep the doorway clear
            _piece(legs, legs_z, tops, cx, cy, tw / 2, td / 2, f.table_height_m, r, inset)
            long_x = tw >= td
            for k in range(f.chairs_per_table):
                side = 1 if k % 2 == 0 else -1
                along = (k // 2 - (f.chairs_per_table - 1) // 4) * (CHAIR_M + 0.1)
                if long_x:
                    sx, sy = cx + along, cy + side * (td / 2 + 0.1 + CHAIR_M / 2)
                else:
                    sx, sy = cx + side * (tw / 2 + 0.1 + CHAIR_M / 2), cy + along
                _piece(legs, legs_z, tops, sx, sy, CHAIR_M / 2, CHAIR_M / 2, f.seat_height_m,
                       r, inset)
    return (np.asarray(legs, float).reshape(-1, 3), np.asarray(legs_z, float).reshape(-1, 2),
            np.asarray(tops, float).reshape(-1, 6))


def _piece(legs: list, legs_z: list, tops: list, cx: float, cy: float, hx: float, hy: float,
           height: float, r: float, inset: float) -> None:
    """A table or chair: four legs at the corners (inset) and its top at ``height``."""
    top_z = height - TOP_HALF_THICKNESS_M
    for sx in (-1, 1):
        for sy in (-1, 1):
            legs.append([cx + sx * (hx - inset), cy + sy * (hy - inset), r])
            legs_z.append([0.0, height - 2 * TOP_HALF_THICKNESS_M])
    tops.append([cx, cy, top_z, hx, hy, TOP_HALF_THICKNESS_M])


def building_world(spec: ArenaSpec, rng: np.random.Generator) -> tuple[Building, World]:
    """The building of ``spec`` drawn from ``rng`` and its rasterized ground truth; WorldError
    (``arena.indoor``) when it leaves too little connected free space."""
    b = draw_building(spec, rng)
    grid = spec.grid()
    world = world_from_obstacles(grid, b.circles, b.boxes)
    if len(b.holes):  # a hole is no cell to cover: occupied in the truth, though never seen
        world = replace(world, occupied=world.occupied | hole_cells(grid, b.holes))
    need = max(1.0, spec.min_free_fraction * grid.rows * grid.cols)
    if np.count_nonzero(largest_free_region(world.occupied)) < need:
        raise WorldError("arena.indoor", f"the building leaves no connected free region of "
                         f"{spec.min_free_fraction:.0%} of the {grid.rows} x {grid.cols} arena "
                         "(fewer low obstacles, or a lower arena.min_free_fraction)")
    return b, world
