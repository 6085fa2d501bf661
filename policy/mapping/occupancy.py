"""The agent's occupancy map M^a_t and the scan type every LiDAR (grid world or MuJoCo) fills.

How a scan is read (one rule for both halves, see ``policy.mapping.worlds`` for the matching
rasterization rule):

* **free**: a cell whose centre lies within ``max_range`` of the scan origin and nearer than
  the ranges of both beams whose directions bracket the direction of that centre. The
  beams passed on both sides of the centre without hitting anything, so the centre is
  outside every obstacle (a single nearest beam could pass beside a centre that lies a
  few centimetres inside an obstacle). Only centres where the two beams are at most half a
  cell apart count (``distance * beam gap <= res / 2``): with sparse beams an occupied cell
  could hide between them. With 360 beams this holds out to 28 cells.
* **occupied**: the cell containing each hit point (range < max_range), nudged 1 mm along
  the beam so that a hit on a cell border lands in the cell that was hit.
* Free evidence wins over a hit, in a scan and across scans: a hit only says that an
  obstacle surface crosses the cell, while a beam that passed the centre says the centre
  (which decides the cell's state) is clear. In the grid world the two never conflict.

The paper says "cells along a beam become free up to the hit, the hit cell occupied"; this is
that rule evaluated at cell centres, which is exact for the centre rasterization and costs one
vectorized pass over the cells within range instead of a march along every beam.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN, GridSpec

_NUDGE_M = 1e-3


@dataclass(frozen=True)
class Scan:
    """A planar 360-degree range scan in the world frame.

    origin: (2,) world x, y of the beam origin, metres.
    angles: (n,) beam directions in the world frame, radians (0 = +x, counter-clockwise).
    ranges: (n,) measured distance along each beam in the horizontal plane, metres; a miss
        is reported as ``max_range`` (anything >= max_range is read as a miss); NaN: no
        return (a dropped beam), which proves nothing: no free cell, no hit.
    max_range: sensor range l, metres.
    returned: (n,) bool or None: False marks a beam whose return was filtered out (a floor
        hit): free up to its range, no hit. None: every range below max_range is a hit.
    """

    origin: np.ndarray
    angles: np.ndarray
    ranges: np.ndarray
    max_range: float
    returned: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not self.max_range > 0:
            raise ValueError(f"scan max_range must be > 0 m, got {self.max_range}")
        if np.shape(self.angles) != np.shape(self.ranges):
            raise ValueError("scan angles and ranges must have the same shape")

    @property
    def hits(self) -> np.ndarray:
        """Bool (n,): beams that hit something before max_range."""
        hit = np.asarray(self.ranges) < self.max_range
        return hit if self.returned is None else hit & np.asarray(self.returned, dtype=bool)

    def points(self) -> np.ndarray:
        """(n, 2) world xy of every beam's end point (hit or max range)."""
        a = np.asarray(self.angles)
        r = np.minimum(np.asarray(self.ranges), self.max_range)
        return np.asarray(self.origin)[None, :] + r[:, None] * np.stack([np.cos(a), np.sin(a)], 1)


def uniform_angles(n: int, offset: float = 0.0) -> np.ndarray:
    """n beam angles evenly spaced over 360 degrees, starting at ``offset`` radians."""
    if n < 1:
        raise ValueError(f"beam count must be >= 1, got {n}")
    return offset + np.arange(n) * (2 * np.pi / n)


class OccupancyMap:
    """Tri-state grid (UNKNOWN / FREE / OCCUPIED) built by integrating scans.

    Storage is padded by a border of ``pad`` cells so that scans near the edge need no bounds
    checks; ``state`` is a view of the interior. The border is never read.
    """

    def __init__(
        self,
        grid: GridSpec,
        max_range_hint: float = 8.0,
        clearance: float | tuple[float, float] = 0.0,
    ) -> None:
        hx, hy = (clearance, clearance) if np.isscalar(clearance) else clearance
        if hx < 0 or hy < 0:
            raise ValueError(f"clearance must be >= 0 m, got {clearance}")
        self.grid = grid
        self.footprint = (float(hx), float(hy))
        """Half extents (x, y) in metres of the box a robot body (kept facing +x) needs
        clear around its position; a scalar clearance c means (c, c). (0, 0) in the grid
        world. With a footprint, a free cell where the box at its centre holds a hit point is
        *blocked* for navigation (``nav_state``), though still mapped free, and cell-to-cell
        paths whose swept box holds one are blocked too (``policy.mapping.clearance``)."""
        self.clearance = max(self.footprint)
        """The larger half extent; > 0 switches the body checks on."""
        self._alloc(int(np.ceil(max(max_range_hint, self.clearance) / grid.resolution)) + 3)
        self._nav: tuple[int, np.ndarray] | None = None
        self._hit_chunks: list[np.ndarray] = []
        self._hit_keys = np.zeros(0, dtype=np.int64)
        """Sorted centimetre keys of the hit points (x major): merging, windows by bisection."""
        self._near: tuple[tuple, np.ndarray] | None = None
        self.east_blocked = np.zeros(grid.shape, dtype=bool)
        """Bool: the footprint swept along the straight path from cell (i, j) to (i, j + 1)
        holds a hit point (only kept with a footprint)."""
        self.north_blocked = np.zeros(grid.shape, dtype=bool)
        """Bool: the same for the path from (i, j) to (i + 1, j)."""
        self.version = 0
        """Bumped on every change; caches keyed on it stay valid until the map changes."""
        self.dirty: tuple[int, int, int, int] = (0, grid.rows, 0, grid.cols)
        """Half-open box (i0, i1, j0, j1) of the cells the last update may have changed."""

    def _alloc(self, pad: int, old: OccupancyMap | None = None) -> None:
        rows, cols = self.grid.shape
        shape = (rows + 2 * pad, cols + 2 * pad)
        self.pad = pad
        self._state = np.full(shape, UNKNOWN, dtype=np.int8)
        self._free = np.zeros(shape, dtype=bool)
        self._hit = np.zeros(shape, dtype=bool)
        self._blk = np.zeros(shape, dtype=bool)
        inner = (slice(pad, pad + rows), slice(pad, pad + cols))
        self.state = self._state[inner]
        self._seen_free = self._free[inner]
        self._seen_hit = self._hit[inner]
        self.blocked = self._blk[inner]
        """Bool: cells whose centre's footprint box holds a hit point."""
        if old is not None:
            self.state[...] = old.state
            self._seen_free[...] = old._seen_free
            self._seen_hit[...] = old._seen_hit
            self.blocked[...] = old.blocked

    def copy(self) -> OccupancyMap:
        out = OccupancyMap.__new__(OccupancyMap)
        out.grid = self.grid
        out.clearance = self.clearance
        out.footprint = self.footprint
        out._nav = None
        self._merge_hits()
        out._hit_keys, out._hit_chunks, out._near = self._hit_keys, [], None
        out.east_blocked = self.east_blocked.copy()
        out.north_blocked = self.north_blocked.copy()
        out._alloc(self.pad, self)
        out.version = self.version
        out.dirty = self.dirty
        return out

    @property
    def free(self) -> np.ndarray:
        return self.state == FREE

    @property
    def unknown(self) -> np.ndarray:
        return self.state == UNKNOWN

    @property
    def occupied(self) -> np.ndarray:
        return self.state == OCCUPIED

    def nav_state(self) -> np.ndarray:
        """The map as navigation sees it: blocked free cells read as OCCUPIED.

        Without inflation this is ``state`` itself (no copy). The safety filter, frontiers
        and the explorers' graphs use it, so the robot never plans into a cell where its body
        would touch an obstacle; coverage uses ``state``.
        """
        if self.clearance <= 0:
            return self.state
        if self._nav is None or self._nav[0] != self.version:
            nav = self.state.copy()
            nav[self.blocked & (nav == FREE)] = OCCUPIED
            self._nav = (self.version, nav)
        return self._nav[1]

    def known_count(self) -> int:
        return int(self.state.size - np.count_nonzero(self.state == UNKNOWN))

    def mark_free(self, cells: np.ndarray) -> int:
        """Mark (k, 2) cells as observed free; returns how many were unknown before."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        before = self.state[cells[:, 0], cells[:, 1]] == UNKNOWN
        self._seen_free[cells[:, 0], cells[:, 1]] = True
        self.state[cells[:, 0], cells[:, 1]] = FREE
        self.version += 1
        if len(cells):
            lo, hi = cells.min(axis=0), cells.max(axis=0) + 1
            self.dirty = (int(lo[0]), int(hi[0]), int(lo[1]), int(hi[1]))
        return int(np.count_nonzero(before))

    def integrate(self, scan: Scan) -> int:
        """Fold one scan into the map; returns n_d, the number of newly known cells."""
        g = self.grid
        res = g.resolution
        ox, oy = float(scan.origin[0]), float(scan.origin[1])
        L = float(scan.max_range)
        reach = int(np.ceil(L / res)) + 2
        if reach > self.pad:
            self._alloc(reach + 1, self.copy())
        angles = np.asarray(scan.angles, dtype=float)
        ranges = np.minimum(np.asarray(scan.ranges, dtype=float), L)
        ci = int(np.floor((oy - g.origin[1]) / res))
        cj = int(np.floor((ox - g.origin[0]) / res))
        if not (-reach < ci < g.rows + reach and -reach < cj < g.cols + reach):
            return 0  # the whole window lies outside the map
        out_by = max(0, -ci, ci - g.rows + 1, -cj, cj - g.cols + 1)  # origin outside the grid
        if out_by + reach > self.pad:
            self._alloc(out_by + reach + 1, self.copy())
        fx = (ox - g.origin[0]) / res - cj
        fy = (oy - g.origin[1]) / res - ci
        width = self._state.shape[1]
        flat_off, dist, beam_lo, beam_hi, cos, sin = _window(fx, fy, res, L, angles, width)
        rows, cols = g.shape
        box = (max(ci - reach, 0), min(ci + reach + 1, rows), max(cj - reach, 0),
               min(cj + reach + 1, cols))
        win = self.state[box[0] : box[1], box[2] : box[3]]
        unknown_before = int(np.count_nonzero(win == UNKNOWN))
        base = (ci + self.pad) * width + (cj + self.pad)
        free_idx = base + flat_off[(dist < ranges[beam_lo]) & (dist < ranges[beam_hi])]
        self._free.ravel()[free_idx] = True
        self._state.ravel()[free_idx] = FREE
        hit = scan.hits
        if np.any(hit):
            r = ranges[hit] + _NUDGE_M
            hj = np.floor((ox - g.origin[0] + r * cos[hit]) / res).astype(np.int64)
            hi = np.floor((oy - g.origin[1] + r * sin[hit]) / res).astype(np.int64)
            hit_idx = (hi + self.pad) * width + (hj + self.pad)
            self._hit.ravel()[hit_idx] = True
            if self.clearance > 0:
                px = ox - g.origin[0] + ranges[hit] * cos[hit]
                py = oy - g.origin[1] + ranges[hit] * sin[hit]
                self._inflate_hits(px, py, width)
                self._block_edges(px, py)
                self._hit_chunks.append(np.stack([px + g.origin[0], py + g.origin[1]], 1))
            keep = hit_idx[~self._free.ravel()[hit_idx]]
            self._state.ravel()[keep] = OCCUPIED
        self.version += 1
        self.dirty = box
        return unknown_before - int(np.count_nonzero(win == UNKNOWN))


    def hit_points(self) -> np.ndarray:
        """(n, 2) world xy of every hit seen so far (kept only with clearance > 0), merged to
        1 cm so that rescanning the same surface does not grow the set; sorted by x then y.
        New hits are merged into a sorted set of centimetre keys, not the whole set re-sorted."""
        self._merge_hits()
        return _cm_points(self._hit_keys)

    def hits_near(self, centre: np.ndarray, reach: float) -> np.ndarray:
        """The hit points within the box of half side ``reach`` [m] around ``centre`` (world
        xy): those of ``hit_points`` with ``|p - centre| <= reach`` in x and in y. The last
        window is kept until the map changes (a decision asks for the same one twice)."""
        key = (self.version, float(centre[0]), float(centre[1]), float(reach))
        if self._near is not None and self._near[0] == key and not self._hit_chunks:
            return self._near[1]
        self._merge_hits()
        c0 = float(centre[0])
        # Keys are x major: the points with x in range are one slice, then filter y.
        lo = np.searchsorted(self._hit_keys, int(np.rint((c0 - reach) * 100.0)) * 2**32)
        hi = np.searchsorted(self._hit_keys, (int(np.rint((c0 + reach) * 100.0)) + 1) * 2**32)
        pts = _cm_points(self._hit_keys[lo:hi])
        pts = pts[np.all(np.abs(pts - np.asarray(centre, dtype=float)) <= reach, axis=1)]
        self._near = (key, pts)
        return pts

    def _merge_hits(self) -> None:
        if self._hit_chunks:
            keys = np.unique(_cm_keys(np.concatenate(self._hit_chunks)))
            self._hit_chunks = []
            at = np.searchsorted(self._hit_keys, keys)
            seen = at < len(self._hit_keys)
            seen[seen] = self._hit_keys[at[seen]] == keys[seen]
            self._hit_keys = np.insert(self._hit_keys, at[~seen], keys[~seen])

    def _block_edges(self, px: np.ndarray, py: np.ndarray) -> None:
        """Mark the cell-to-cell paths (centre to axial neighbour's centre) whose swept
        footprint holds one of the hit points at grid-origin relative metres ``px``, ``py``."""
        res = self.grid.resolution
        hx, hy = self.footprint
        rows, cols = self.grid.shape
        r = int(np.ceil(self.clearance / res)) + 1
        off = np.arange(-r - 1, r + 1)
        hi = np.floor(py / res).astype(np.int64)
        hj = np.floor(px / res).astype(np.int64)
        ii, jj = np.broadcast_arrays(hi[:, None, None] + off[None, :, None],
                                     hj[:, None, None] + off[None, None, :])
        x, y = px[:, None, None], py[:, None, None]
        cx, cy = (jj + 0.5) * res, (ii + 0.5) * res
        inside = (ii >= 0) & (ii < rows) & (jj >= 0) & (jj < cols)
        east = inside & (np.abs(y - cy) < hy) & (x > cx - hx) & (x < cx + res + hx)
        north = inside & (np.abs(x - cx) < hx) & (y > cy - hy) & (y < cy + res + hy)
        self.east_blocked[ii[east], jj[east]] = True
        self.north_blocked[ii[north], jj[north]] = True

    def _inflate_hits(self, px: np.ndarray, py: np.ndarray, width: int) -> None:
        """Block every cell whose centre's footprint box holds a hit point (grid-origin
        relative metres ``px``, ``py``)."""
        res = self.grid.resolution
        hx, hy = self.footprint
        reach = int(np.ceil(self.clearance / res)) + 1
        off = np.arange(-reach, reach + 1)
        hj = np.floor(px / res).astype(np.int64)
        hi = np.floor(py / res).astype(np.int64)
        ci = hi[:, None, None] + off[None, :, None]
        cj = hj[:, None, None] + off[None, None, :]
        dx = (cj + 0.5) * res - px[:, None, None]
        dy = (ci + 0.5) * res - py[:, None, None]
        near = (np.abs(dx) < hx) & (np.abs(dy) < hy)
        ok = near & (ci >= -self.pad) & (ci < self.grid.rows + self.pad)
        ok &= (cj >= -self.pad) & (cj < self.grid.cols + self.pad)
        idx = (ci + self.pad) * width + (cj + self.pad)
        self._blk.ravel()[idx[ok]] = True


def _cm_keys(xy: np.ndarray) -> np.ndarray:
    """One int64 per (n, 2) point: x then y in whole centimetres (``np.rint(100 v)``, what
    ``np.round(v, 2)`` rounds to; |x| < 2**30 cm, |y| < 2**31 cm), ordered as (x, y)."""
    k = np.rint(np.asarray(xy, dtype=float) * 100.0).astype(np.int64)
    return k[:, 0] * 2**32 + (k[:, 1] + 2**31)


def _cm_points(keys: np.ndarray) -> np.ndarray:
    """(n, 2) world xy of centimetre keys: exactly ``np.round(v, 2)`` of the points keyed."""
    kx = keys >> 32
    ky = (keys - (kx << 32)) - 2**31
    return np.column_stack([kx, ky]) / 100.0


_WINDOW_CACHE: dict[tuple, tuple[np.ndarray, ...]] = {}


def _window(
    fx: float, fy: float, res: float, L: float, angles: np.ndarray, width: int
) -> tuple[np.ndarray, ...]:
    """Cells within range of an origin at fractional position (fx, fy) inside its cell.

    Returns flat offsets of those cells from the origin's cell in a padded array of row
    length ``width``, the distance from the origin to each centre (metres), the indices of
    the two beams whose directions bracket the direction of that centre, and the beams'
    cosines and sines. Cached: in the grid
    world every scan starts at a cell centre, so this is computed once per map shape.
    """
    key = (int(fx * 1e9 + 0.5), int(fy * 1e9 + 0.5), res, L, len(angles), float(angles[0]),
           float(angles[-1]), width)
    out = _WINDOW_CACHE.get(key)
    if out is not None:
        return out
    reach = int(np.ceil(L / res)) + 1
    off = np.arange(-reach, reach + 1)
    di, dj = np.meshgrid(off, off, indexing="ij")
    dx = (dj + 0.5 - fx) * res
    dy = (di + 0.5 - fy) * res
    dist = np.hypot(dx, dy)
    lo, hi = _bracketing_beams(np.arctan2(dy, dx).ravel(), angles)
    lo, hi = lo.reshape(dist.shape), hi.reshape(dist.shape)
    gap = np.mod(angles[hi] - angles[lo], 2 * np.pi)
    # A centre can only be proven free where the beams are at most half a cell apart: an
    # occupied cell (a square of side res in the grid world) cannot slip between them.
    keep = (dist <= L) & (dist * gap <= 0.5 * res)
    out = (
        (di[keep] * width + dj[keep]).astype(np.int64),
        dist[keep],
        lo[keep],
        hi[keep],
        np.cos(angles),
        np.sin(angles),
    )
    if len(_WINDOW_CACHE) > 256:
        _WINDOW_CACHE.clear()
    _WINDOW_CACHE[key] = out
    return out


def _bracketing_beams(phi: np.ndarray, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the two beams on either side of each direction ``phi`` (radians).

    A centre is free only if both beams passed it: a beam that merely passed beside a
    centre lying just inside an obstacle (less than the beam spacing away) proves nothing.
    """
    n = len(angles)
    if n == 1:
        z = np.zeros(phi.shape, dtype=np.int64)
        return z, z
    wrapped = np.mod(angles, 2 * np.pi)
    order = np.argsort(wrapped, kind="stable")
    sa = wrapped[order]
    p = np.mod(phi, 2 * np.pi)
    hi = np.searchsorted(sa, p, side="left") % n
    lo = np.where(sa[hi] == p, hi, (hi - 1) % n)
    return order[lo], order[hi]
