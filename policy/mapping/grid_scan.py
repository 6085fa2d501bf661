"""The grid LiDAR's scan folded straight into an occupancy map: ``GridLidar.scan`` then
``OccupancyMap.integrate`` in one pass over the occupied cells within range, same bits.

Per origin position inside its cell (in the grid world always the centre) one table is
built from the very templates the two steps use, with a row per cell c within the LiDAR's
reach: for beam b, 2^(S - 1 - s) where s is the index (in range order) of b's segment in c
(0 if b does not cross c), and for map cell w, 1 where an obstacle in c stops one of the two
beams bracketing w's centre before that centre. One product of the 0/1 occupancy of those
cells with the table gives both answers: the highest set bit of a beam's sum is its first
blocked segment (exact: sums of distinct powers of two in float32), and a centre is free
where its count is 0. This replaces a gather over every segment of every beam and a pass over
the window by one small matrix-vector product.
"""

from __future__ import annotations

import numpy as np

from trailblaze.policy.mapping import kernels
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN, GridSpec
from trailblaze.policy.mapping.grid_lidar import GridLidar
from trailblaze.policy.mapping.occupancy import _NUDGE_M, OccupancyMap, _window


class GridScanner:
    """``scan_into(map, occupied, grid, origin)`` == ``map.integrate(lidar.scan(...))``."""

    def __init__(self, lidar: GridLidar) -> None:
        self.lidar = lidar
        self._tables: dict[tuple[int, int], tuple] = {}

    def scan_into(
        self, amap: OccupancyMap, occupied: np.ndarray, grid: GridSpec, origin: np.ndarray
    ) -> int:
        """Scan from world ``origin`` over the ground truth and integrate; returns n_d."""
        lidar = self.lidar
        L = lidar.max_range
        res = grid.resolution
        reach = int(np.ceil(L / res)) + 2
        ox, oy = float(origin[0]), float(origin[1])
        ci = int(np.floor((oy - grid.origin[1]) / res))
        cj = int(np.floor((ox - grid.origin[0]) / res))
        if (amap.clearance > 0 or reach > amap.pad or amap.grid is not grid
                or not (0 <= ci < grid.rows and 0 <= cj < grid.cols)):
            return amap.integrate(lidar.scan(occupied, grid, np.asarray(origin, dtype=float)))
        fx = (ox - grid.origin[0]) / res - cj
        fy = (oy - grid.origin[1]) / res - ci
        pad = lidar._pad_width(res)
        if lidar._occ is not occupied or lidar._occ_pad is None:
            lidar._occ = occupied
            lidar._occ_pad = np.pad(np.asarray(occupied, bool), pad, constant_values=True)
        occ = lidar._occ_pad
        tpl = lidar._template(int(fx * 1e9 + 0.5), int(fy * 1e9 + 0.5), res, occ.shape[1])
        width = amap._state.shape[1]
        win = _window(fx, fy, res, L, lidar.angles, width)
        tables = self._table(tpl, win, occ.shape[1], L)
        if tables is None:  # too many segments per beam for exact float32 sums
            return amap.integrate(lidar.scan(occupied, grid, np.asarray(origin, dtype=float)))
        r, table, t_enter, n_seg, free_base = tables
        near = occ[ci + pad - r : ci + pad + r + 1, cj + pad - r : cj + pad + r + 1]
        n_beams = len(t_enter)
        flat_off, _, _, _, cos, sin = win
        rows, cols = grid.shape
        box = (max(ci - reach, 0), min(ci + reach + 1, rows), max(cj - reach, 0),
               min(cj + reach + 1, cols))
        view = amap.state[box[0] : box[1], box[2] : box[3]]
        base = (ci + amap.pad) * width + (cj + amap.pad)
        if kernels.ENABLED:
            n_d = kernels.scan_apply(
                near, table, n_beams, free_base, flat_off, base, amap._free.ravel(),
                amap._state.ravel(), amap._hit.ravel(), t_enter, n_seg, cos, sin,
                ox - grid.origin[0], oy - grid.origin[1], res, amap.pad, width, view,
                _NUDGE_M)
            amap.version += 1
            amap.dirty = box
            return int(n_d)
        sums = near.ravel().astype(np.float32) @ table
        unknown_before = int(np.count_nonzero(view == UNKNOWN))
        free_idx = base + flat_off[free_base & (sums[n_beams:] == 0)]
        amap._free.ravel()[free_idx] = True
        amap._state.ravel()[free_idx] = FREE
        hit = np.flatnonzero(sums[:n_beams] > 0)
        if len(hit):
            first = n_seg - np.frexp(sums[hit])[1]
            rh = t_enter[hit, first] + _NUDGE_M
            hj = np.floor((ox - grid.origin[0] + rh * cos[hit]) / res).astype(np.int64)
            hi = np.floor((oy - grid.origin[1] + rh * sin[hit]) / res).astype(np.int64)
            hit_idx = (hi + amap.pad) * width + (hj + amap.pad)
            amap._hit.ravel()[hit_idx] = True
            keep = hit_idx[~amap._free.ravel()[hit_idx]]
            amap._state.ravel()[keep] = OCCUPIED
        amap.version += 1
        amap.dirty = box
        return unknown_before - int(np.count_nonzero(view == UNKNOWN))

    def _table(self, tpl: tuple, win: tuple, lidar_width: int, L: float) -> tuple | None:
        key = (id(tpl[0]), id(win[0]))
        got = self._tables.get(key)
        if got is not None and got[0] is tpl[0] and got[1] is win[0]:
            return got[2]
        if len(self._tables) > 64:
            self._tables.clear()
        out = _fused_tables(tpl, win, lidar_width, L)
        self._tables[key] = (tpl[0], win[0], out)
        return out


def _split(flat: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """(di, dj) of flat offsets ``di * width + dj`` with |dj| < width / 2."""
    di = np.floor_divide(flat + width // 2, width)
    return di, flat - di * width


def _fused_tables(tpl: tuple, win: tuple, lidar_width: int, L: float) -> tuple | None:
    """(r, table, t_enter, S, free_base): half-width r of the cells in reach, the (cells,
    beams + window centres) float32 table, the template's entry ranges, its segment count S
    and the centres free when nothing is in reach (nearer than L); None past 24 segments."""
    t_enter, flat, valid = tpl
    flat_off, dist, lo, hi = win[:4]
    di, dj = _split(flat, lidar_width)
    r = int(max(np.abs(di[valid]).max(initial=0), np.abs(dj[valid]).max(initial=0)))
    side = 2 * r + 1
    n_beams, n_seg = t_enter.shape
    if n_seg > 24:
        return None
    beam = np.broadcast_to(np.arange(n_beams)[:, None], t_enter.shape)
    seg = np.broadcast_to(np.arange(n_seg)[None, :], t_enter.shape)
    cell = (di + r) * side + (dj + r)
    # Entry range of each beam into each cell (inf: not crossed), for the free rule.
    T = np.full((side * side, n_beams), np.inf)
    np.minimum.at(T, (cell[valid], beam[valid]), t_enter[valid])
    # First segment of each beam in each cell (a beam crosses a cell once: one segment).
    rank = np.full((side * side, n_beams), n_seg)
    np.minimum.at(rank, (cell[valid], beam[valid]), seg[valid])
    bits = np.where(rank < n_seg, np.ldexp(1.0, n_seg - 1 - np.minimum(rank, n_seg - 1)), 0.0)
    blocks = (T[:, lo] <= dist) | (T[:, hi] <= dist)
    table = np.concatenate([bits, blocks], axis=1).astype(np.float32)
    return r, table, t_enter, n_seg, dist < L
