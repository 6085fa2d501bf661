"""Drop-offs (``arena.indoor.dropoff``): holes in the floor, such as a stair-well.

* **Drawn** (``draw_holes``) after the rest of the building, from the same arena stream (a
  building without them draws exactly as before): one square hole of whole cells per drawn
  room, ``size_m`` on a side, a cell from the room's walls, clear of the doorways, the
  furniture and the low obstacles. The hole's cells are occupied in the ground truth (no
  cell to cover), though nothing stands there.
* **Physics** (``add_floor``): the floor is then boxes around the holes, top at z = 0, over a
  lower floor (the geom ``floor``) ``depth_m`` below, so a legged robot that walks in really
  falls. The LiDAR's beams pass over a hole at the scan plane: no return, it maps free.
* **Sensing**: a 2-D LiDAR cannot see a drop, so the robot knows a hole only from its map:
  with ``marked`` (the default) the run gives its ``LiveMap`` the holes as a keepout layer
  (``keepout_border``: the border grown by ``KEEPOUT_MARGIN_M``), as a real deployment marks a
  stair-well in the map; unmarked, nothing tells the robot.
* **Watched** (``DropoffWatch``): each control step, the robot's footprint box overlapping a
  hole counts one drop-off event (once per entry); in planar mode, where nothing falls,
  the trunk's centre over a hole ends the run as a fall.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from trailblaze.policy.mapping.grid import GridSpec
from trailblaze.policy.mapping.worlds import WorldError
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.world.maps import merge_cells
from trailblaze.sim.world.terrain import FLOOR_GEOM_GROUP

KEEPOUT_MARGIN_M = 0.05
"""How far beyond a hole's edge the keepout border lies, metres (the map's inflation)."""
FLOOR_HALF_THICKNESS_M = 0.05
CLEAR_M = 0.1
"""Gap kept between a hole and furniture or a low obstacle, metres."""


def draw_holes(spec: Any, b: Any, near_door: np.ndarray, rng: np.random.Generator
               ) -> np.ndarray:
    """(h, 4) cx, cy, hx, hy of the building ``b``'s holes (``spec.indoor.dropoff``); a
    WorldError (``arena.indoor.dropoff``) when the rooms cannot hold them."""
    d, c = spec.indoor.dropoff, float(spec.cell_size_m)
    things = [(t[0], t[1], t[3], t[4]) for t in b.tops]
    things += [tuple(x) for x, k in zip(b.boxes, b.kinds, strict=True) if k == "low"]
    holes: list[list[float]] = []
    for r in rng.permutation(len(b.rooms)):
        if len(holes) == d.count:
            break
        i0, j0, i1, j1 = b.rooms[int(r)]
        n = max(1, round(float(rng.uniform(*d.size_m)) / c))
        cand = []
        for i in range(i0 + 1, i1 - n):
            for j in range(j0 + 1, j1 - n):
                if near_door[i:i + n, j:j + n].any():
                    continue
                cx, cy, h = (j + n / 2) * c, (i + n / 2) * c, n * c / 2
                if any(abs(cx - x) < h + hx + CLEAR_M and abs(cy - y) < h + hy + CLEAR_M
                       for x, y, hx, hy in things):
                    continue
                cand.append([cx, cy, h, h])
        if cand:
            holes.append(cand[int(rng.integers(len(cand)))])
    if len(holes) < d.count:
        raise WorldError("arena.indoor.dropoff", f"count {d.count}: only {len(holes)} room(s) "
                         f"hold a hole of {list(d.size_m)} m a cell from the walls and clear "
                         "of doors and furniture (fewer or smaller holes, or larger rooms)")
    return np.asarray(holes, dtype=float).reshape(-1, 4)


def hole_cells(grid: GridSpec, holes: np.ndarray) -> np.ndarray:
    """Bool (rows, cols): cells whose centre lies in a hole."""
    i, j = np.mgrid[0:grid.rows, 0:grid.cols]
    x = grid.origin[0] + (j + 0.5) * grid.resolution
    y = grid.origin[1] + (i + 0.5) * grid.resolution
    out = np.zeros(grid.shape, dtype=bool)
    for cx, cy, hx, hy in holes:
        out |= (np.abs(x - cx) < hx) & (np.abs(y - cy) < hy)
    return out


def keepout_border(holes: np.ndarray, margin: float = KEEPOUT_MARGIN_M,
                   step: float = 0.02) -> np.ndarray:
    """(n, 2) world xy points every ``step`` metres along each hole's border grown by
    ``margin``: the keepout layer's points for the body-aware filter."""
    out = []
    for cx, cy, hx, hy in holes:
        ax, ay = hx + margin, hy + margin
        xs = np.linspace(cx - ax, cx + ax, max(2, int(np.ceil(2 * ax / step)) + 1))
        ys = np.linspace(cy - ay, cy + ay, max(2, int(np.ceil(2 * ay / step)) + 1))
        out += [np.column_stack([xs, np.full_like(xs, cy - ay)]),
                np.column_stack([xs, np.full_like(xs, cy + ay)]),
                np.column_stack([np.full_like(ys, cx - ax), ys]),
                np.column_stack([np.full_like(ys, cx + ax), ys])]
    return np.concatenate(out) if out else np.zeros((0, 2))


def add_floor(spec: mujoco.MjSpec, size_m: tuple[float, float], cell: float,
              holes: np.ndarray, depth: float, friction: tuple[float, float, float],
              rgba: tuple[float, float, float, float]) -> None:
    """The floor with holes: boxes ``floor_{k}`` (top at z = 0) covering the arena and a metre
    beyond, except the holes; the lower floor ``floor`` (a plane) ``depth`` below."""
    w, h = size_m
    m = int(np.ceil(1.0 / cell))  # cells of floor beyond the arena (under the walls)
    rows, cols = round(h / cell) + 2 * m, round(w / cell) + 2 * m
    solid = np.ones((rows, cols), dtype=bool)
    grid = GridSpec(rows, cols, cell, (-m * cell, -m * cell))
    solid &= ~hole_cells(grid, holes)
    common = dict(contype=C.FLOOR_CONTYPE, conaffinity=C.FLOOR_CONAFFINITY,
                  group=FLOOR_GEOM_GROUP, friction=list(friction), condim=3, rgba=list(rgba))
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                            pos=[w / 2, h / 2, -depth], size=[w / 2 + 1.0, h / 2 + 1.0, 0.05],
                            **common)
    for k, (i0, j0, i1, j1) in enumerate(merge_cells(solid)):
        spec.worldbody.add_geom(
            name=f"floor_{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[(j0 + j1) / 2 * cell - m * cell, (i0 + i1) / 2 * cell - m * cell,
                 -FLOOR_HALF_THICKNESS_M],
            size=[(j1 - j0) / 2 * cell, (i1 - i0) / 2 * cell, FLOOR_HALF_THICKNESS_M], **common)


class DropoffWatch:
    """Counts the robot's footprint entering a hole; in planar mode a trunk over one falls."""

    def __init__(self, holes: np.ndarray, footprint: tuple[float, float], data: Any,
                 trunk: int, planar: bool) -> None:
        self.holes = np.asarray(holes, dtype=float).reshape(-1, 4)
        self.footprint = footprint
        self.data, self.trunk, self.planar = data, trunk, planar
        self.count = 0
        """Drop-off events: entries of the footprint into a hole."""
        self._inside = False
        self.events: list[tuple[float, tuple[float, float]]] = []
        """(sim time, trunk xy) of each event."""

    def _overlap(self, grow: tuple[float, float]) -> bool:
        x, y = (float(v) for v in self.data.xpos[self.trunk][:2])
        h = self.holes
        return bool(np.any((np.abs(x - h[:, 0]) < h[:, 2] + grow[0])
                           & (np.abs(y - h[:, 1]) < h[:, 3] + grow[1])))

    def update(self) -> bool:
        """True when the footprint has just entered a hole (a new event)."""
        inside = self._overlap(self.footprint)
        new = inside and not self._inside
        self._inside = inside
        if new:
            self.count += 1
            xy = self.data.xpos[self.trunk]
            self.events.append((float(self.data.time), (float(xy[0]), float(xy[1]))))
        return new

    def fall_reason(self) -> str | None:
        """Planar: the trunk's centre over a hole is a fall (nothing else makes one fall)."""
        if self.planar and self._overlap((0.0, 0.0)):
            x, y = (float(v) for v in self.data.xpos[self.trunk][:2])
            return f"fell into a drop-off at ({x:.2f}, {y:.2f}) m"
        return None
