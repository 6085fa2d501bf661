"""Arenas from map files (``arena.kind: map``): a ROS map_server map or a plain image.

A map_server YAML names its ``image`` (PGM or PNG, relative to the YAML), ``resolution``
(metres per pixel), ``origin`` ([x, y, yaw] of the image's lower-left pixel corner in the
map frame), ``negate``, ``occupied_thresh`` and ``free_thresh``. As map_server reads it
(trinary mode), a pixel's occupancy probability is ``(255 - v) / 255`` (``v / 255`` with
``negate``; colour images: the mean of the channels; a transparent pixel is unknown), above
``occupied_thresh`` occupied, below ``free_thresh`` free, unknown in between. A plain image
is read the same way with the scenario's ``resolution_m`` and ``origin_m``, the thresholds
map_server's defaults (0.65, 0.196).

Resampling to the arena's cells (any pixel size, finer or coarser): a cell is occupied when
any pixel overlapping it is occupied (a thin wall never vanishes), free when more than half of
the pixels overlapping it are free and none is occupied, unknown otherwise. Unknown cells are
outside the arena: they are solid like walls (the robot cannot go where the map does not
know), and the grid is cropped to the cells the map knows plus a ring of one unknown cell.
The solid cells are merged into few axis-aligned boxes (``merge_cells``), the arena's wall
geoms; the ground truth rasterized
from those boxes is exactly the solid cells. The arena's lower-left corner is world (0, 0);
``MapGrid.offset_m`` is where that corner lies in the map frame (map = world + offset).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from trailblaze.policy.mapping.grid import GridSpec
from trailblaze.policy.mapping.worlds import (
    World,
    WorldError,
    largest_free_region,
    world_from_obstacles,
)
from trailblaze.sim.world.spec import MAX_CELLS, ArenaSpec, MapSource

DEFAULT_OCCUPIED_THRESH = 0.65
DEFAULT_FREE_THRESH = 0.196
IMAGE_SUFFIXES = (".pgm", ".png")
_FIELD = "arena.map"


@dataclass(frozen=True)
class MapGrid:
    """A map resampled to cells: row i grows with y (the image's bottom row is row 0)."""

    free: np.ndarray
    """(rows, cols) bool: free cells."""
    occupied: np.ndarray
    """(rows, cols) bool: occupied cells (the rest, neither, are unknown)."""
    cell_size_m: float
    offset_m: tuple[float, float]
    """Map-frame (x, y) of the arena's lower-left corner (world (0, 0)), metres."""
    source: str
    """The file the pixels came from."""

    @property
    def solid(self) -> np.ndarray:
        """Cells that get wall geoms: occupied or unknown."""
        return ~self.free

    @property
    def size_m(self) -> tuple[float, float]:
        rows, cols = self.free.shape
        return (cols * self.cell_size_m, rows * self.cell_size_m)


def resolve_map_path(file: str, base: Path | None) -> Path:
    """The map file a scenario means: absolute as given; relative from the scenario file's
    folder ``base`` when it exists there, else from the working directory."""
    p = Path(file)
    if not p.is_absolute() and base is not None and (base / p).exists():
        return base / p
    return p


def read_pixels(path: Path, field: str) -> tuple[np.ndarray, np.ndarray]:
    """(grey value 0-255 float (h, w), transparent bool (h, w)) of a PGM / PNG image; row 0
    is the image's top."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            im.load()
            mode = im.mode
            if mode in ("RGBA", "LA", "PA") or (mode == "P" and "transparency" in im.info):
                rgba = np.asarray(im.convert("RGBA"), dtype=float)
                grey, alpha = rgba[..., :3].mean(axis=2), rgba[..., 3]
                return grey, alpha < 128
            if mode in ("I", "I;16", "I;16B", "F"):  # 16-bit PGM: scale to 0-255
                arr = np.asarray(im, dtype=float)
                top = 65535.0 if arr.max(initial=0) > 255 else 255.0
                return arr * (255.0 / top), np.zeros(arr.shape, dtype=bool)
            grey = np.asarray(im.convert("RGB"), dtype=float).mean(axis=2)
            return grey, np.zeros(grey.shape, dtype=bool)
    except FileNotFoundError:
        raise WorldError(field, f"no such image file {str(path)!r}") from None
    except (UnidentifiedImageError, OSError, ValueError) as err:
        raise WorldError(field, f"cannot read {str(path)!r} as a PGM / PNG image: "
                         f"{str(err).splitlines()[0] if str(err) else type(err).__name__}"
                         ) from None


def _number(doc: dict[str, Any], key: str, where: str, default: float | None = None) -> float:
    v = doc.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise WorldError(f"{where}.{key}", f"must be a finite number, got {v!r}")
    return float(v)


def read_map_yaml(path: Path) -> dict[str, Any]:
    """The map_server fields of ``path``, checked: image (a Path), resolution, origin
    (x, y), negate, occupied_thresh, free_thresh. WorldError names the YAML's field."""
    where = f"{_FIELD}.file {path}"
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise WorldError(f"{_FIELD}.file", f"no such file {str(path)!r}") from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise WorldError(f"{_FIELD}.file", f"cannot read {str(path)!r}: {first}") from None
    if not isinstance(doc, dict):
        raise WorldError(f"{_FIELD}.file", f"{str(path)!r} must be a map_server YAML mapping "
                         "(image, resolution, origin, negate, occupied_thresh, free_thresh)")
    image = doc.get("image")
    if not isinstance(image, str) or not image:
        raise WorldError(f"{where}: image", f"must name the map's PGM / PNG file, got {image!r}")
    res = _number(doc, "resolution", where)
    if res <= 0:
        raise WorldError(f"{where}: resolution", f"must be > 0 metres per pixel, got {res}")
    origin = doc.get("origin", [0.0, 0.0, 0.0])
    if (not isinstance(origin, list) or len(origin) not in (2, 3) or
            not all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                    for v in origin)):
        raise WorldError(f"{where}: origin", f"must be [x, y, yaw] finite numbers, got {origin!r}")
    if len(origin) == 3 and abs(float(origin[2])) > 1e-9:
        raise WorldError(f"{where}: origin", f"yaw must be 0 (rotated maps are not supported), "
                         f"got {origin[2]}")
    negate = doc.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise WorldError(f"{where}: negate", f"must be 0 or 1, got {negate!r}")
    occ = _number(doc, "occupied_thresh", where, DEFAULT_OCCUPIED_THRESH)
    free = _number(doc, "free_thresh", where, DEFAULT_FREE_THRESH)
    _check_thresholds(occ, free, where)
    mode = doc.get("mode", "trinary")
    if mode != "trinary":
        raise WorldError(f"{where}: mode", f"must be trinary (the default), got {mode!r}")
    img = Path(image)
    return {"image": img if img.is_absolute() else path.parent / img, "resolution": res,
            "origin": (float(origin[0]), float(origin[1])), "negate": bool(negate),
            "occupied_thresh": occ, "free_thresh": free}


def _check_thresholds(occ: float, free: float, where: str) -> None:
    if not 0 <= free <= 1:
        raise WorldError(f"{where}: free_thresh", f"must be in [0, 1], got {free}")
    if not 0 <= occ <= 1:
        raise WorldError(f"{where}: occupied_thresh", f"must be in [0, 1], got {occ}")
    if not free < occ:
        raise WorldError(f"{where}: free_thresh", f"must be below occupied_thresh ({occ}), "
                         f"got {free}")


def classify(grey: np.ndarray, transparent: np.ndarray, negate: bool, occupied_thresh: float,
             free_thresh: float) -> tuple[np.ndarray, np.ndarray]:
    """(free, occupied) pixel masks by map_server's trinary rule (module docstring)."""
    p = grey / 255.0 if negate else (255.0 - grey) / 255.0
    occupied = (p > occupied_thresh) & ~transparent
    free = (p < free_thresh) & ~transparent
    return free, occupied


def resample(free_px: np.ndarray, occ_px: np.ndarray, res: float, cell: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """Pixel masks (image rows: top first) -> (free, occupied) cells (row 0: the bottom),
    by the rule of the module docstring; the cells tile the image from its lower-left
    corner (the last row / column may reach past the image: its missing pixels are unknown)."""
    free_px, occ_px = free_px[::-1], occ_px[::-1]  # row 0 = bottom = smallest y
    h, w = free_px.shape
    rows, cols = math.ceil(h * res / cell - 1e-9), math.ceil(w * res / cell - 1e-9)
    if rows * cols > MAX_CELLS:
        raise WorldError(f"{_FIELD}.file", f"the map is {rows} x {cols} cells of {cell} m; at "
                         f"most {MAX_CELLS} cells (use a larger arena.cell_size_m)")

    def spans(n_cells: int, n_px: int) -> tuple[np.ndarray, np.ndarray]:
        edges = np.arange(n_cells + 1) * cell / res  # cell edges in pixel units
        lo = np.clip(np.floor(edges[:-1] + 1e-9), 0, n_px).astype(np.int64)
        hi = np.clip(np.ceil(edges[1:] - 1e-9), 0, n_px).astype(np.int64)
        return lo, np.maximum(hi, lo)

    r0, r1 = spans(rows, h)
    c0, c1 = spans(cols, w)

    def box_sums(mask: np.ndarray) -> np.ndarray:
        s = np.zeros((h + 1, w + 1), dtype=np.int64)
        s[1:, 1:] = np.cumsum(np.cumsum(mask, axis=0), axis=1)
        return (s[r1][:, c1] - s[r0][:, c1] - s[r1][:, c0] + s[r0][:, c0])

    n_px = (r1 - r0)[:, None] * (c1 - c0)[None, :]
    n_occ, n_free = box_sums(occ_px), box_sums(free_px)
    occupied = n_occ > 0
    free = ~occupied & (2 * n_free > n_px) & (n_px > 0)
    return free, occupied


def merge_cells(mask: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Cover the True cells of ``mask`` exactly with few rectangles (i0, j0, i1, j1),
    half-open: greedy, each rectangle the longest run of a row extended over the rows above
    while the same run is wholly True and not yet covered."""
    todo = np.array(mask, dtype=bool)
    rows, cols = todo.shape
    out = []
    for i in range(rows):
        j = 0
        while j < cols:
            if not todo[i, j]:
                j += 1
                continue
            j1 = j
            while j1 < cols and todo[i, j1]:
                j1 += 1
            i1 = i + 1
            while i1 < rows and todo[i1, j:j1].all():
                i1 += 1
            todo[i:i1, j:j1] = False
            out.append((i, j, i1, j1))
            j = j1
    return out


def load_map(src: MapSource, cell: float, base: Path | None = None) -> MapGrid:
    """The map of ``src`` resampled to ``cell`` metres, cropped to what it knows (WorldError
    naming the field for a broken map: missing image, bad thresholds, nothing free)."""
    path = resolve_map_path(src.file, base)
    if path.suffix.lower() in (".yaml", ".yml"):
        if src.resolution_m is not None or any(src.origin_m):
            raise WorldError(f"{_FIELD}.resolution_m", "only for a plain image; a map_server "
                             "YAML gives its own resolution and origin")
        meta = read_map_yaml(path)
        grey, clear = read_pixels(meta["image"], f"{_FIELD}.file {path}: image")
        res, origin = meta["resolution"], meta["origin"]
        free_px, occ_px = classify(grey, clear, meta["negate"], meta["occupied_thresh"],
                                   meta["free_thresh"])
        source = str(meta["image"])
    elif path.suffix.lower() in IMAGE_SUFFIXES:
        if src.resolution_m is None:
            raise WorldError(f"{_FIELD}.resolution_m", "a plain image needs its resolution "
                             "(metres per pixel, > 0); or give a map_server .yaml")
        res, origin = float(src.resolution_m), tuple(src.origin_m)
        grey, clear = read_pixels(path, f"{_FIELD}.file")
        free_px, occ_px = classify(grey, clear, False, DEFAULT_OCCUPIED_THRESH,
                                   DEFAULT_FREE_THRESH)
        source = str(path)
    else:
        raise WorldError(f"{_FIELD}.file", f"must be a map_server .yaml or a .pgm / .png image, "
                         f"got {src.file!r}")
    free, occupied = resample(free_px, occ_px, res, cell)
    if not free.any():
        raise WorldError(f"{_FIELD}.file", f"{source!r} has no free cell at {cell} m cells "
                         "(check negate and the thresholds: free pixels are the light ones)")
    known = free | occupied
    ii, jj = np.nonzero(known)
    i0, i1, j0, j1 = ii.min(), ii.max() + 1, jj.min(), jj.max() + 1
    # one unknown (solid) cell around what the map knows: nothing free on the grid's border,
    # so a start's footprint check sees the edge as it sees a wall
    offset = (float(origin[0]) + float(j0 - 1) * cell, float(origin[1]) + float(i0 - 1) * cell)
    return MapGrid(np.pad(free[i0:i1, j0:j1], 1), np.pad(occupied[i0:i1, j0:j1], 1),
                   float(cell), offset, source)


def wall_boxes_of(grid: MapGrid) -> np.ndarray:
    """(n, 4) cx, cy, hx, hy of the merged solid cells, world metres."""
    c = grid.cell_size_m
    rects = merge_cells(grid.solid)
    return np.array([[(j0 + j1) * c / 2, (i0 + i1) * c / 2, (j1 - j0) * c / 2, (i1 - i0) * c / 2]
                     for i0, j0, i1, j1 in rects], dtype=float).reshape(-1, 4)


def map_world(spec: ArenaSpec, base: Path | None = None) -> tuple[ArenaSpec, World, np.ndarray,
                                                                 tuple[float, float],
                                                                 tuple[int, int] | None]:
    """What ``arena.kind: map`` builds: (the spec with the map's size, the ground truth of
    the merged wall boxes, their (n, 2) z spans, the map-frame corner, the start cell of
    ``start_m`` or None)."""
    src = spec.map
    assert src is not None
    grid_map = load_map(src, float(spec.cell_size_m), base)
    rows, cols = grid_map.free.shape
    sized = spec.model_copy(update={"size_m": grid_map.size_m})
    grid = GridSpec(rows, cols, float(spec.cell_size_m), (0.0, 0.0))
    boxes = wall_boxes_of(grid_map)
    world = world_from_obstacles(grid, None, boxes)
    if not np.array_equal(world.occupied, grid_map.solid):  # the boxes are the cells
        raise AssertionError("map walls do not rasterize to the map's solid cells")
    need = max(1.0, spec.min_free_fraction * rows * cols)
    if np.count_nonzero(largest_free_region(world.occupied)) < need:
        raise WorldError("arena.map.file", f"the map's largest connected free region is under "
                         f"arena.min_free_fraction {spec.min_free_fraction:.0%} of its "
                         f"{rows} x {cols} cells")
    box_z = np.tile([0.0, float(src.wall_height_m)], (len(boxes), 1))
    start = None
    if src.start_m is not None:
        x, y = (float(v) - o for v, o in zip(src.start_m, grid_map.offset_m, strict=True))
        i, j = grid.world_to_cell(np.array([x, y]))
        if not (0 <= i < rows and 0 <= j < cols) or not grid_map.free[i, j]:
            raise WorldError("arena.map.start_m", f"{list(src.start_m)} (map frame) is not on a "
                             "free cell of the map")
        start = (int(i), int(j))
    return sized, world, box_z, grid_map.offset_m, start
