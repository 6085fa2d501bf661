"""An occupancy map for worlds that change and places the LiDAR cannot see: ``LiveMap``.

Two additions to ``OccupancyMap``, each off unless asked for (a plain ``OccupancyMap`` is what
every forest and lab run uses, unchanged):

* **Clearing things that moved** (``clear_dynamic``): a per-cell hit / miss log-odds, as
  real occupancy mappers keep it. Each scan adds ``LOG_ODDS_MISS`` (negative) to every cell
  whose centre the beams passed (the map's own free rule) and ``LOG_ODDS_HIT`` to every cell
  a beam ended in (the nudged hit cell, once per scan), clamped to ``LOG_ODDS_CLAMP``. The
  body-aware filter's hit points are kept per hit cell; when a cell's log-odds drops below 0
  its hit points are dropped, and the footprint blocks (``blocked``, ``east_blocked``,
  ``north_blocked``) around them are rebuilt from the hit points that remain. A person's
  trail of hits thus fades once the robot has seen through where the person stood (about
  three scans), while a wall, whose cells a beam never passes, keeps its hits. The cost: a
  thin obstacle the beams miss for a few scans in a row (a 3 cm table leg) can fade too.
* **Keepout** (``set_keepout``): cells the robot is told about rather than sees, such as a
  stair-well a 2-D LiDAR passes over: kept OCCUPIED whatever the scans say, and points along
  their border (given by the caller, e.g. grown by a margin) act as permanent hit points for
  the body-aware filter, so the footprint keeps out exactly as it keeps off a wall.
"""

from __future__ import annotations

import numpy as np

from trailblaze.policy.mapping.grid import OCCUPIED, GridSpec
from trailblaze.policy.mapping.occupancy import (
    _NUDGE_M,
    OccupancyMap,
    Scan,
    _cm_keys,
    _cm_points,
    _window,
)

LOG_ODDS_HIT = 0.85
"""Added to a cell a beam ended in, per scan (p = 0.7)."""
LOG_ODDS_MISS = -0.4
"""Added to a cell whose centre the beams passed, per scan (p = 0.4)."""
LOG_ODDS_CLAMP = (-2.0, 3.5)
"""Bounds of a cell's log-odds, so that a cell seen long as one thing can still change."""


class LiveMap(OccupancyMap):
    """``OccupancyMap`` with optional dynamic clearing and a keepout layer (module doc)."""

    def __init__(self, grid: GridSpec, max_range_hint: float = 8.0,
                 clearance: float | tuple[float, float] = 0.0, *,
                 clear_dynamic: bool = False) -> None:
        super().__init__(grid, max_range_hint, clearance)
        self.clear_dynamic = clear_dynamic
        self.log_odds = np.zeros(grid.shape, dtype=np.float32)
        """Per cell: hit / miss log-odds (kept only with ``clear_dynamic``)."""
        self.keepout = np.zeros(grid.shape, dtype=bool)
        """Cells kept OCCUPIED whatever the scans say (``set_keepout``)."""
        self.cleared_points = 0
        """Hit points dropped so far because their cell was seen through."""
        self._dyn_keys = np.zeros(0, dtype=np.int64)
        self._dyn_cells = np.zeros(0, dtype=np.int64)
        self._keep_keys = np.zeros(0, dtype=np.int64)

    def set_keepout(self, cells: np.ndarray, border: np.ndarray) -> None:
        """Keep the bool ``cells`` (grid shape) OCCUPIED; ``border``: (n, 2) world xy points
        that block the footprint for good (never cleared)."""
        self.keepout = np.asarray(cells, dtype=bool).copy()
        pts = np.asarray(border, dtype=float).reshape(-1, 2)
        if self.clearance > 0 and len(pts):
            ox, oy = self.grid.origin
            px, py = pts[:, 0] - ox, pts[:, 1] - oy
            self._inflate_hits(px, py, self._state.shape[1])
            self._block_edges(px, py)
            self._hit_chunks.append(pts.copy())
            self._keep_keys = np.unique(_cm_keys(pts))
        self.state[self.keepout] = OCCUPIED
        self.version += 1
        self.dirty = (0, self.grid.rows, 0, self.grid.cols)

    def integrate(self, scan: Scan) -> int:
        n_d = super().integrate(scan)
        if self.keepout.any():
            self.state[self.keepout] = OCCUPIED
        if self.clear_dynamic:
            self._clear(scan)
        return n_d

    # ------------------------------------------------------------------ clearing
    def _clear(self, scan: Scan) -> None:
        g, res = self.grid, self.grid.resolution
        rows, cols = g.shape
        ox, oy = float(scan.origin[0]), float(scan.origin[1])
        L = float(scan.max_range)
        angles = np.asarray(scan.angles, dtype=float)
        ranges = np.minimum(np.asarray(scan.ranges, dtype=float), L)
        ci = int(np.floor((oy - g.origin[1]) / res))
        cj = int(np.floor((ox - g.origin[0]) / res))
        fx, fy = (ox - g.origin[0]) / res - cj, (oy - g.origin[1]) / res - ci
        width = self._state.shape[1]
        off, dist, lo, hi, cos, sin = _window(fx, fy, res, L, angles, width)
        off = off[(dist < ranges[lo]) & (dist < ranges[hi])]
        di = np.rint(off / width).astype(np.int64)
        ii, jj = ci + di, cj + (off - di * width)
        ok = (ii >= 0) & (ii < rows) & (jj >= 0) & (jj < cols)
        lo_odds = self.log_odds
        lo_odds[ii[ok], jj[ok]] += LOG_ODDS_MISS
        hit = scan.hits
        if np.any(hit):
            r = ranges[hit]
            hj = np.floor((ox - g.origin[0] + (r + _NUDGE_M) * cos[hit]) / res).astype(np.int64)
            hi_ = np.floor((oy - g.origin[1] + (r + _NUDGE_M) * sin[hit]) / res).astype(np.int64)
            inside = (hi_ >= 0) & (hi_ < rows) & (hj >= 0) & (hj < cols)
            flat = hi_[inside] * cols + hj[inside]
            lo_odds.ravel()[np.unique(flat)] += LOG_ODDS_HIT
            if self.clearance > 0 and len(flat):
                pts = np.stack([ox + r[inside] * cos[hit][inside],
                                oy + r[inside] * sin[hit][inside]], 1)
                keys = np.concatenate([self._dyn_keys, _cm_keys(pts)])
                cells = np.concatenate([self._dyn_cells, flat])
                # One cell per key, the latest (np.unique keeps the first: look from the end).
                _, first = np.unique(keys[::-1], return_index=True)
                keep = len(keys) - 1 - first
                self._dyn_keys, self._dyn_cells = keys[keep], cells[keep]
        np.clip(lo_odds, *LOG_ODDS_CLAMP, out=lo_odds)
        gone = lo_odds.ravel()[self._dyn_cells] < 0
        if not gone.any():
            return
        keys = self._dyn_keys[gone]
        self._dyn_keys, self._dyn_cells = self._dyn_keys[~gone], self._dyn_cells[~gone]
        keys = keys[~np.isin(keys, self._keep_keys)]
        self._merge_hits()
        before = len(self._hit_keys)
        self._hit_keys = self._hit_keys[~np.isin(self._hit_keys, keys)]
        self.cleared_points += before - len(self._hit_keys)
        if len(keys):
            self._rebuild(_cm_points(keys))

    def _rebuild(self, gone: np.ndarray) -> None:
        """Recompute the footprint blocks around the dropped hit points ``gone`` (world xy)
        from the hit points that remain."""
        g, res, pad = self.grid, self.grid.resolution, self.pad
        rows, cols = g.shape
        r = int(np.ceil(self.clearance / res)) + 3  # beyond every cell a point can block
        pi = np.floor((gone[:, 1] - g.origin[1]) / res).astype(np.int64)
        pj = np.floor((gone[:, 0] - g.origin[0]) / res).astype(np.int64)
        i0, i1 = int(pi.min()) - r, int(pi.max()) + r + 1
        j0, j1 = int(pj.min()) - r, int(pj.max()) + r + 1
        a0, a1 = max(i0, -pad), min(i1, rows + pad)
        b0, b1 = max(j0, -pad), min(j1, cols + pad)
        self._blk[a0 + pad:a1 + pad, b0 + pad:b1 + pad] = False
        e0, e1, f0, f1 = max(i0, 0), min(i1, rows), max(j0, 0), min(j1, cols)
        self.east_blocked[e0:e1, f0:f1] = False
        self.north_blocked[e0:e1, f0:f1] = False
        self.version += 1
        centre = np.array([g.origin[0] + (j0 + j1) / 2 * res, g.origin[1] + (i0 + i1) / 2 * res])
        half = (max(i1 - i0, j1 - j0) / 2 + r) * res
        rest = self.hits_near(centre, half)
        if len(rest):
            px, py = rest[:, 0] - g.origin[0], rest[:, 1] - g.origin[1]
            self._inflate_hits(px, py, self._state.shape[1])
            self._block_edges(px, py)
        d = self.dirty
        self.dirty = (min(d[0], e0), max(d[1], e1), min(d[2], f0), max(d[3], f1))
