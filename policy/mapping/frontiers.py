"""Frontiers, coverage rho, neighbourhood counts Gamma and the potential field Phi.

All distances here are in cell units (equal to metres at the paper's r_g = 1 m), so a
policy trained on one resolution reads the same numbers on another.
"""

from __future__ import annotations

import numpy as np

from trailblaze.policy.mapping import kernels
from trailblaze.policy.mapping.grid import FREE, UNKNOWN


def frontier_mask(
    state: np.ndarray, full: np.ndarray | None = None, offset: tuple[int, int] = (0, 0)
) -> np.ndarray:
    """Bool mask of free cells with at least one unknown cell among their 8 neighbours.

    Cells outside the map are not unknown: the map border is not a frontier. With ``full``
    given, ``state`` is the block of ``full`` starting at ``offset`` and neighbours are read
    from ``full`` (used to refresh only the part of the mask a scan changed).
    """
    if full is None:
        full, offset = state, (0, 0)
    i0, j0 = offset
    h, w = state.shape
    rows, cols = full.shape
    a0, a1, b0, b1 = max(i0 - 1, 0), min(i0 + h + 1, rows), max(j0 - 1, 0), min(j0 + w + 1, cols)
    unk = np.zeros((h + 2, w + 2), dtype=bool)
    unk[a0 - i0 + 1 : a1 - i0 + 1, b0 - j0 + 1 : b1 - j0 + 1] = full[a0:a1, b0:b1] == UNKNOWN
    rowor = unk[:, :-2] | unk[:, 1:-1] | unk[:, 2:]
    near = rowor[:-2] | rowor[1:-1] | rowor[2:]
    return near & (state == FREE)


def coverage(state: np.ndarray, gt_occupied: np.ndarray) -> float:
    """rho = known-free cells that are free in the ground truth / ground-truth free cells."""
    gt_free = ~gt_occupied
    n = int(np.count_nonzero(gt_free))
    if n == 0:
        return 1.0
    return float(np.count_nonzero((state == FREE) & gt_free)) / n


class WindowCounts:
    """Gamma_type counts in the (2k+1)^2 window around every cell, kept up to date.

    Channels of ``counts``: 0 free (traversable), 1 unknown, 2 occupied (non-traversable),
    3 frontier. Cells outside the map count as occupied: the arena is walled (a documented
    reading of Eq. (gamma), which does not say what lies past the border). Counts are stored
    for every cell and for a ring of cells one step outside the map (a waypoint may lie
    there), and ``update`` recomputes only the part a scan can have changed.
    """

    def __init__(self, state: np.ndarray, k: int = 3, frontier: np.ndarray | None = None):
        self.k = int(k)
        self.win = (2 * self.k + 1) ** 2
        rows, cols = state.shape
        self.shape = (rows, cols)
        self.frontier = frontier_mask(state) if frontier is None else frontier
        # The three counted types packed in one int32 per cell, padded by k + 1 cells of
        # "occupied" (code 0): free = 1, unknown = 1 << 6, frontier = 1 << 12. A window sum
        # of codes holds all three counts at once (each <= 49 < 64).
        p = self.k + 1
        self._p = p
        self._code = np.zeros((rows + 2 * p, cols + 2 * p), dtype=np.int32)
        # Packed window sums for cells -1..rows and -1..cols (index = cell + 1).
        self._sums = np.zeros((rows + 2, cols + 2), dtype=np.int32)
        self.version = 0
        """Bumped by every ``update``."""
        self.update(state, (0, rows, 0, cols), frontier_known=frontier is not None)

    def update(
        self, state: np.ndarray, box: tuple[int, int, int, int], frontier_known: bool = False
    ) -> None:
        """Refresh after the cells in ``box`` = (i0, i1, j0, j1) (half-open) changed."""
        rows, cols = self.shape
        i0, i1, j0, j1 = box
        k, p = self.k, self._p
        if kernels.ENABLED:
            kernels.window_update(state, self.frontier, self._code, self._sums,
                                  np.array(box, dtype=np.int64), k, p, frontier_known,
                                  _FRONTIER_SHIFT)
            self.version += 1
            return
        if not frontier_known:
            # Frontier status can change one cell around the changed box.
            a0, a1, b0, b1 = max(i0 - 1, 0), min(i1 + 1, rows), max(j0 - 1, 0), min(j1 + 1, cols)
            self.frontier[a0:a1, b0:b1] = frontier_mask(state[a0:a1, b0:b1], state, (a0, b0))
            i0, i1, j0, j1 = a0, a1, b0, b1
        sub = state[i0:i1, j0:j1]
        self._code[p + i0 : p + i1, p + j0 : p + j1] = _CODE_OF_STATE[sub + 1] + (
            self.frontier[i0:i1, j0:j1] << _FRONTIER_SHIFT
        )
        # Window sums of cells within k of the changed box (cells -1..rows, -1..cols).
        c0, c1 = max(i0 - k, -1), min(i1 + k, rows + 1)
        d0, d1 = max(j0 - k, -1), min(j1 + k, cols + 1)
        src = self._code[p + c0 - k : p + c1 + k, p + d0 - k : p + d1 + k]
        # Window sums from an integral image (exact: integer sums in any order).
        w = 2 * k + 1
        ii = np.zeros((src.shape[0] + 1, src.shape[1] + 1), dtype=np.int32)
        np.cumsum(src, axis=0, out=ii[1:, 1:])
        np.cumsum(ii[1:, 1:], axis=1, out=ii[1:, 1:])
        self._sums[c0 + 1 : c1 + 1, d0 + 1 : d1 + 1] = (
            ii[w:, w:] - ii[:-w, w:] - ii[w:, :-w] + ii[:-w, :-w]
        )
        self.version += 1

    def _unpack(self, s: np.ndarray) -> np.ndarray:
        out = np.empty((len(s), 4), dtype=np.int32)
        out[:, 0] = s & 63
        out[:, 1] = (s >> _UNKNOWN_SHIFT) & 63
        out[:, 2] = self.win - out[:, 0] - out[:, 1]
        out[:, 3] = s >> _FRONTIER_SHIFT
        return out

    def counts_around(self, cell: tuple[int, int]) -> np.ndarray:
        """(9, 4) counts of the 3 x 3 block of cells centred on ``cell`` (row-major: action
        order), which may reach one cell outside the map."""
        i, j = int(cell[0]) + 1, int(cell[1]) + 1
        return self._unpack(self._sums[i - 1 : i + 2, j - 1 : j + 2].ravel())

    def counts(self, cells: np.ndarray) -> np.ndarray:
        """(n, 4) int counts (free, unknown, occupied, frontier) for (n, 2) cells.

        Cells may lie at most one cell outside the map.
        """
        return self._unpack(self._sums[np.asarray(cells[:, 0]) + 1, np.asarray(cells[:, 1]) + 1])


_UNKNOWN_SHIFT = 6
_FRONTIER_SHIFT = 12
# Code of a cell by state + 1 (UNKNOWN, FREE, OCCUPIED).
_CODE_OF_STATE = np.array([1 << _UNKNOWN_SHIFT, 1, 0], dtype=np.int32)


def potential(
    frontier_cells: np.ndarray, unknown_counts: np.ndarray, agent: tuple[int, int]
) -> float:
    """Phi_t = max over frontiers f of Gamma_unknown(f) / ||f - v_a||, Eq. (potential_field).

    Distances in cells, floored at 1 so a frontier under the agent gives a finite value.
    Returns 0 when there is no frontier.
    """
    if len(frontier_cells) == 0:
        return 0.0
    d = np.hypot(frontier_cells[:, 0] - agent[0], frontier_cells[:, 1] - agent[1])
    return float(np.max(unknown_counts / np.maximum(d, 1.0)))
