"""Grid geometry: the one conversion between world metres and grid cells, and the cell states.

Convention (docs/DESIGN.md): world x east, y north. Cell (i, j) is row i, column j; row i grows
with y and column j with x. Cell (i, j) covers
``[x0 + j*res, x0 + (j+1)*res) x [y0 + i*res, y0 + (i+1)*res)`` and its centre is at
``(x0 + (j + 0.5) res, y0 + (i + 0.5) res)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

UNKNOWN = np.int8(-1)
FREE = np.int8(0)
OCCUPIED = np.int8(1)


@dataclass(frozen=True)
class GridSpec:
    """Shape and placement of a grid.

    rows, cols: number of cells along y and x.
    resolution: cell edge length in metres (the paper's r_g).
    origin: world (x, y) of the outer corner of cell (0, 0), metres.
    """

    rows: int
    cols: int
    resolution: float = 1.0
    origin: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if int(self.rows) < 1 or int(self.cols) < 1:
            raise ValueError(
                f"grid size must be at least 1 x 1 cells, got {self.rows} x {self.cols}"
            )
        if not self.resolution > 0:
            raise ValueError(f"grid resolution must be > 0 m, got {self.resolution}")

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.rows), int(self.cols))

    @property
    def size_m(self) -> tuple[float, float]:
        """Extent (width along x, height along y) in metres."""
        return (self.cols * self.resolution, self.rows * self.resolution)

    def cell_center(self, i: np.ndarray | int, j: np.ndarray | int) -> np.ndarray:
        """World (x, y) of cell centres; broadcasts over arrays, returns shape (..., 2)."""
        x = self.origin[0] + (np.asarray(j, dtype=float) + 0.5) * self.resolution
        y = self.origin[1] + (np.asarray(i, dtype=float) + 0.5) * self.resolution
        return np.stack(np.broadcast_arrays(x, y), axis=-1)

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """Integer (i, j) of the cell containing world points ``xy`` (..., 2); may be outside."""
        xy = np.asarray(xy, dtype=float)
        j = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        i = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return np.stack([i, j], axis=-1)

    def contains(self, i: np.ndarray | int, j: np.ndarray | int) -> np.ndarray:
        """True where (i, j) lies inside the grid."""
        i = np.asarray(i)
        j = np.asarray(j)
        return (i >= 0) & (i < self.rows) & (j >= 0) & (j < self.cols)

    def centers(self) -> np.ndarray:
        """World (x, y) of every cell centre, shape (rows, cols, 2)."""
        ii, jj = np.meshgrid(np.arange(self.rows), np.arange(self.cols), indexing="ij")
        return self.cell_center(ii, jj)
