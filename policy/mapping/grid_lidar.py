"""The grid world's LiDAR: exact ray casting against the ground-truth cells as solid squares.

Beams stop at the first occupied cell or at the grid border (the arena's boundary walls);
a beam that meets neither within ``max_range`` is a miss and reports ``max_range``.
"""

from __future__ import annotations

import numpy as np

from trailblaze.policy.mapping.grid import GridSpec
from trailblaze.policy.mapping.occupancy import Scan, uniform_angles


class GridLidar:
    """360-degree LiDAR for the grid world (range l = 5 m and 360 beams by default)."""

    def __init__(self, max_range: float = 5.0, beams: int = 360) -> None:
        if not max_range > 0:
            raise ValueError(f"lidar range must be > 0 m, got {max_range}")
        if beams < 1:
            raise ValueError(f"lidar beams must be >= 1, got {beams}")
        self.max_range = float(max_range)
        self.angles = uniform_angles(beams)
        self._dir = np.stack([np.cos(self.angles), np.sin(self.angles)], axis=1)

    def scan(self, occupied: np.ndarray, grid: GridSpec, origin: np.ndarray) -> Scan:
        """Cast every beam from world ``origin`` over the bool ground truth ``occupied``.

        ``occupied`` is treated as immutable: the padded copy is cached by identity.
        """
        origin = np.asarray(origin, dtype=float)
        res = grid.resolution
        ci = int(np.floor((origin[1] - grid.origin[1]) / res))
        cj = int(np.floor((origin[0] - grid.origin[0]) / res))
        fx = (origin[0] - grid.origin[0]) / res - cj
        fy = (origin[1] - grid.origin[1]) / res - ci
        pad = self._pad_width(res)
        if self._occ is not occupied or self._occ_pad is None:
            self._occ = occupied
            self._occ_pad = np.pad(np.asarray(occupied, bool), pad, constant_values=True)
        occ = self._occ_pad
        width = occ.shape[1]
        t_enter, flat, valid = self._template(int(fx * 1e9 + 0.5), int(fy * 1e9 + 0.5), res, width)
        if not (0 <= ci < grid.rows and 0 <= cj < grid.cols):
            raise ValueError(f"lidar origin {origin.tolist()} is outside the grid")
        blocked = occ.ravel()[flat + ((ci + pad) * width + cj + pad)]
        blocked &= valid
        first = np.argmax(blocked, axis=1)
        rows = np.arange(len(first))
        ranges = np.where(blocked[rows, first], t_enter[rows, first], self.max_range)
        return Scan(origin, self.angles, ranges, self.max_range)

    _occ: np.ndarray | None = None
    _occ_pad: np.ndarray | None = None

    def _pad_width(self, res: float) -> int:
        return int(np.ceil(self.max_range / res)) + 3

    def _template(self, qx: int, qy: int, res: float, width: int) -> tuple[np.ndarray, ...]:
        """Per beam: entry ranges, flat offsets (row length ``width``) of the cells crossed.

        (qx, qy) is the origin's fractional position in its cell, in units of 1e-9 cells.
        """
        if not hasattr(self, "_templates"):
            self._templates: dict[tuple, tuple[np.ndarray, ...]] = {}
        key = (qx, qy, res, width)
        out = self._templates.get(key)
        if out is None:
            if len(self._templates) > 256:
                self._templates.clear()
            t, di, dj, valid = _ray_template(qx * 1e-9, qy * 1e-9, res, self._dir, self.max_range)
            out = (t, di * width + dj, valid)
            self._templates[key] = out
        return out


def _ray_template(
    fx: float, fy: float, res: float, dirs: np.ndarray, max_range: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Cells crossed by each beam from fractional position (fx, fy) of the origin cell.

    Returns (t_enter, di, dj, valid), each (n_beams, n_segments): the range at which the beam
    enters the cell at offset (di, dj), and whether that segment starts within max_range.
    """
    n = len(dirs)
    m = int(np.ceil(max_range / res)) + 2
    steps = np.arange(m)
    ts = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for axis, p in ((0, fx), (1, fy)):
            d = dirs[:, axis]
            first = np.where(d > 0, np.floor(p) + 1, np.ceil(p) - 1)
            lines = first[:, None] + np.sign(d)[:, None] * steps[None, :]
            t = (lines - p) * res / d[:, None]
            t[~np.isfinite(t) | (t <= 0)] = np.inf
            ts.append(t)
    t = np.concatenate([np.zeros((n, 1)), ts[0], ts[1]], axis=1)
    t.sort(axis=1)
    t_end = np.append(t[:, 1:], np.full((n, 1), np.inf), axis=1)
    valid = (t < max_range) & (t_end > t + 1e-9)  # a beam grazing a corner passes
    t0 = np.where(valid, t, 0.0)
    mid = t0 + 0.5 * np.where(valid, np.minimum(t_end - t0, res), 0.0)
    px = fx * res + mid * dirs[:, 0:1]
    py = fy * res + mid * dirs[:, 1:2]
    dj = np.floor(px / res).astype(np.int64)
    di = np.floor(py / res).astype(np.int64)
    di[~valid] = 0
    dj[~valid] = 0
    return np.where(valid, t, max_range), di, dj, valid
