"""Information gain on the grid: how many unknown cells lie within a radius of each cell."""

from __future__ import annotations

import numpy as np


def unknown_within(unknown: np.ndarray, radius: float) -> np.ndarray:
    """(rows, cols) int32: unknown cells whose centre lies within ``radius`` cells of each cell.

    Disc of centre distances sqrt(di^2 + dj^2) <= radius (the cell itself included); cells
    outside the map count as known. One cumulative sum along the rows, then one difference of
    two shifted slices per disc row (2 * floor(radius) + 1 array operations, no loop over
    cells).
    """
    rows, cols = unknown.shape
    r = max(int(np.floor(radius + 1e-9)), 0)
    pad = np.zeros((rows + 2 * r, cols + 2 * r + 1), dtype=np.int32)
    pad[r : r + rows, r + 1 : r + 1 + cols] = unknown
    cs = np.cumsum(pad, axis=1)  # cs[:, k] = sum of pad[:, :k + 1]; pad column 0 is zero
    out = np.zeros((rows, cols), dtype=np.int32)
    for di in range(-r, r + 1):
        w = int(np.floor(np.sqrt(max(radius * radius - di * di, 0.0)) + 1e-9))
        band = cs[r + di : r + di + rows]
        # Map column j is pad column j + r + 1: columns j - w .. j + w of row i + di.
        out += band[:, r + 1 + w : r + 1 + w + cols] - band[:, r - w : r - w + cols]
    return out
