"""Ground-truth worlds: random arenas of circles and boxes, the one rasterization rule, starts.

Rasterization rule (shared by the grid world and the MuJoCo arena): a cell is occupied iff
its *centre* lies inside an obstacle, boundary included, after growing every obstacle by
``margin`` metres (0 by default). For a circle (cx, cy, r): ``|c - centre| <= r + margin``.
For an axis-aligned box (cx, cy, hx, hy): ``|x - cx| <= hx + margin and |y - cy| <= hy +
margin``. The paper leaves this open; the centre rule keeps a cell's state equal to what a
ray cast towards the cell's centre can tell, which is how ``OccupancyMap`` reads a scan.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from trailblaze.policy.mapping.grid import GridSpec

# 4-connectivity: with the corner rule (a diagonal move needs one free orthogonal
# neighbour) two cells are mutually reachable exactly when they are 4-connected.
_FOUR = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)


class WorldError(ValueError):
    """A world spec that cannot be realised; ``field`` names the offending option (the
    physics arena uses scenario field paths: ``arena.obstacles``, ``start``)."""

    def __init__(self, field_name: str, message: str) -> None:
        super().__init__(f"{field_name}: {message}")
        self.field = field_name
        self.message = message


@dataclass(frozen=True)
class WorldConfig:
    """Random arena, paper defaults (Table "Parameters")."""

    rows: int = 50
    """Cells along y (the paper's h)."""
    cols: int = 50
    """Cells along x (the paper's w)."""
    resolution: float = 1.0
    """Cell size r_g, metres."""
    circles: int = 45
    """Number of circular obstacles n_o; centres uniform over the arena, overlaps allowed."""
    radius: tuple[float, float] = (1.0, 3.0)
    """Circle radius range [r_min, r_max], metres, drawn uniformly."""
    boxes: int = 0
    """Number of axis-aligned box obstacles."""
    box_half: tuple[float, float] = (0.25, 1.0)
    """Box half-extent range per axis, metres, drawn uniformly."""
    margin: float = 0.0
    """Obstacle growth applied by the rasterization rule, metres."""
    min_free_fraction: float = 0.2
    """Draws whose largest connected free region is smaller than this share of the arena are
    redrawn; after ``max_tries`` draws the config is rejected as unplaceable."""
    max_tries: int = 50
    """Redraws allowed before giving up."""

    def validate(self) -> None:
        if self.rows < 1 or self.cols < 1:
            raise WorldError("size", f"must be at least 1 x 1 cells, got {self.rows} x {self.cols}")
        if not self.resolution > 0:
            raise WorldError("resolution", f"must be > 0 m, got {self.resolution}")
        if self.circles < 0:
            raise WorldError("obstacles", f"must be >= 0, got {self.circles}")
        if self.boxes < 0:
            raise WorldError("boxes", f"must be >= 0, got {self.boxes}")
        lo, hi = self.radius
        if not (0 < lo <= hi):
            raise WorldError("radius", f"need 0 < r_min <= r_max, got [{lo}, {hi}]")
        blo, bhi = self.box_half
        if not (0 < blo <= bhi):
            raise WorldError("box_half", f"need 0 < min <= max, got [{blo}, {bhi}]")
        if self.margin < 0:
            raise WorldError("margin", f"must be >= 0 m, got {self.margin}")
        if not (0 < self.min_free_fraction <= 1):
            raise WorldError("min_free_fraction", "must be in (0, 1]")


@dataclass
class World:
    """A ground-truth arena: obstacle geometry in metres and its rasterized grid."""

    grid: GridSpec
    circles: np.ndarray
    """(n, 3) float: cx, cy, r in world metres."""
    boxes: np.ndarray
    """(m, 4) float: cx, cy, hx, hy (axis-aligned) in world metres."""
    occupied: np.ndarray = field(repr=False)
    """(rows, cols) bool ground-truth occupancy by the centre rule."""
    margin: float = 0.0

    @property
    def free(self) -> np.ndarray:
        return ~self.occupied

    @property
    def n_free(self) -> int:
        return int(np.count_nonzero(~self.occupied))

    def largest_region(self) -> np.ndarray:
        """Bool mask of the largest 4-connected free region."""
        return largest_free_region(self.occupied)


def rasterize(
    grid: GridSpec, circles: np.ndarray, boxes: np.ndarray, margin: float = 0.0
) -> np.ndarray:
    """Occupancy of ``grid`` by the centre rule (module docstring); bool (rows, cols)."""
    occ = np.zeros(grid.shape, dtype=bool)
    res = grid.resolution
    x0, y0 = grid.origin
    # Cell-centre coordinates along each axis.
    xs = x0 + (np.arange(grid.cols) + 0.5) * res
    ys = y0 + (np.arange(grid.rows) + 0.5) * res
    circles = np.asarray(circles, dtype=float).reshape(-1, 3)
    if len(circles):
        # All circles at once, in chunks that bound memory to ~4M cell-circle pairs.
        cx, cy = xs[None, :], ys[:, None]
        chunk = max(1, 4_000_000 // occ.size)
        for k in range(0, len(circles), chunk):
            c = circles[k : k + chunk]
            rr = c[:, 2] + margin
            d2 = (cx[None] - c[:, 0, None, None]) ** 2 + (cy[None] - c[:, 1, None, None]) ** 2
            occ |= np.any(d2 <= (rr * rr + 1e-12)[:, None, None], axis=0)
    for cx, cy, hx, hy in np.asarray(boxes, dtype=float).reshape(-1, 4):
        inx = np.abs(xs - cx) <= hx + margin + 1e-12
        iny = np.abs(ys - cy) <= hy + margin + 1e-12
        occ |= iny[:, None] & inx[None, :]
    return occ


def largest_free_region(occupied: np.ndarray) -> np.ndarray:
    """Bool mask of the largest 4-connected component of free cells (empty if none)."""
    labels, n = ndimage.label(~occupied, structure=_FOUR)
    if n == 0:
        return np.zeros_like(occupied, dtype=bool)
    sizes = np.bincount(labels.ravel())[1:]
    return labels == (1 + int(np.argmax(sizes)))


def generate_world(rng: np.random.Generator, config: WorldConfig | None = None) -> World:
    """Draw a random arena as in the paper: centres uniform, radii ~ U[r_min, r_max]."""
    cfg = config or WorldConfig()
    cfg.validate()
    grid = GridSpec(cfg.rows, cfg.cols, cfg.resolution)
    w, h = grid.size_m
    need = cfg.min_free_fraction * grid.rows * grid.cols
    for _ in range(cfg.max_tries):
        circles = np.column_stack(
            [
                rng.uniform(0.0, w, cfg.circles),
                rng.uniform(0.0, h, cfg.circles),
                rng.uniform(cfg.radius[0], cfg.radius[1], cfg.circles),
            ]
        ).reshape(-1, 3)
        boxes = np.column_stack(
            [
                rng.uniform(0.0, w, cfg.boxes),
                rng.uniform(0.0, h, cfg.boxes),
                rng.uniform(cfg.box_half[0], cfg.box_half[1], cfg.boxes),
                rng.uniform(cfg.box_half[0], cfg.box_half[1], cfg.boxes),
            ]
        ).reshape(-1, 4)
        occ = rasterize(grid, circles, boxes, cfg.margin)
        if np.count_nonzero(largest_free_region(occ)) >= max(need, 1):
            return World(grid, circles, boxes, occ, cfg.margin)
    raise WorldError(
        "obstacles",
        f"cannot place {cfg.circles} circles and {cfg.boxes} boxes in a {cfg.rows} x {cfg.cols} "
        f"arena leaving a connected free region of {cfg.min_free_fraction:.0%} "
        f"(tried {cfg.max_tries} draws); use fewer or smaller obstacles",
    )


def world_from_obstacles(
    grid: GridSpec,
    circles: np.ndarray | None = None,
    boxes: np.ndarray | None = None,
    margin: float = 0.0,
) -> World:
    """A world from an explicit obstacle list (metres)."""
    c = np.zeros((0, 3)) if circles is None else np.asarray(circles, dtype=float).reshape(-1, 3)
    b = np.zeros((0, 4)) if boxes is None else np.asarray(boxes, dtype=float).reshape(-1, 4)
    return World(grid, c, b, rasterize(grid, c, b, margin), margin)


def random_start(world: World, rng: np.random.Generator,
                 half_extent: tuple[float, float] = (0.0, 0.0)) -> tuple[int, int]:
    """A uniformly drawn free cell of the largest connected free region.

    With ``half_extent`` (a body's axis-aligned half extents, metres), only cells whose
    centre leaves that box clear of every obstacle qualify: draws are repeated from the same
    stream until one fits, so a seed whose first draw fits keeps its start.
    """
    region = world.largest_region()
    cells = np.argwhere(region)
    if len(cells) == 0:
        raise WorldError("start", "the arena has no free cell")
    if not any(half_extent):
        i, j = cells[rng.integers(len(cells))]
        return int(i), int(j)
    for _ in range(64):
        i, j = cells[rng.integers(len(cells))]
        if footprint_clear(world, world.grid.cell_center(int(i), int(j)), half_extent):
            return int(i), int(j)
    centres = world.grid.cell_center(cells[:, 0], cells[:, 1])
    ok = footprint_clear_many(world, centres, half_extent)
    if not ok.any():
        raise WorldError("start", f"no free cell leaves the robot's {2 * half_extent[0]:.2f} x "
                         f"{2 * half_extent[1]:.2f} m footprint clear of obstacles")
    i, j = cells[ok][rng.integers(int(ok.sum()))]
    return int(i), int(j)


def footprint_clear_many(world: World, xy: np.ndarray, half_extent: tuple[float, float]
                         ) -> np.ndarray:
    """For each point (n, 2): does an axis-aligned box of ``half_extent`` centred there stay
    clear of every circle and box of ``world`` (touching counts as a hit)?"""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    hx, hy = half_extent
    ok = np.ones(len(xy), dtype=bool)
    if len(world.circles):
        c = world.circles
        dx = np.maximum(np.abs(xy[:, None, 0] - c[None, :, 0]) - hx, 0.0)
        dy = np.maximum(np.abs(xy[:, None, 1] - c[None, :, 1]) - hy, 0.0)
        ok &= (np.hypot(dx, dy) > c[None, :, 2]).all(axis=1)
    if len(world.boxes):
        b = world.boxes
        ox = np.abs(xy[:, None, 0] - b[None, :, 0]) < hx + b[None, :, 2]
        oy = np.abs(xy[:, None, 1] - b[None, :, 1]) < hy + b[None, :, 3]
        ok &= ~(ox & oy).any(axis=1)
    return ok


def footprint_clear(world: World, xy, half_extent: tuple[float, float]) -> bool:
    """``footprint_clear_many`` for one point."""
    return bool(footprint_clear_many(world, np.asarray(xy, dtype=float), half_extent)[0])


def check_start(world: World, cell: tuple[int, int]) -> None:
    """Reject a start outside the grid, inside an obstacle, or boxed into a small pocket."""
    i, j = cell
    if not world.grid.contains(i, j):
        raise WorldError("start", f"cell {cell} is outside the {world.grid.rows} x "
                         f"{world.grid.cols} grid")
    if world.occupied[i, j]:
        raise WorldError("start", f"cell {cell} is inside an obstacle")
    labels, _ = ndimage.label(~world.occupied, structure=_FOUR)
    if np.count_nonzero(labels == labels[i, j]) < np.count_nonzero(world.largest_region()):
        raise WorldError(
            "start", f"cell {cell} is boxed in: it is not in the largest connected free region"
        )
