"""Frontiers, coverage rho, neighbourhood counts Gamma and the potential field Phi.

All distances here are in cell units (equal to metres at the paper's r_g = 1 m), so a
policy trained on one resolution reads the same numbers on another.
"""

from __future__ import annotations

import numpy as np

from policy.grid import FREE, OCCUPIED, UNKNOWN


def frontier_mask(state: np.ndarray) -> np.ndarray:
    """Bool mask of free cells with at least one unknown cell among their 8 neighbours.

    Cells outside the map are not unknown: the map border is not a frontier.
    """
    unk = np.pad(state == UNKNOWN, 1, constant_values=False)
    near = (
        unk[:-2, :-2] | unk[:-2, 1:-1] | unk[:-2, 2:]
        | unk[1:-1, :-2] | unk[1:-1, 2:]
        | unk[2:, :-2] | unk[2:, 1:-1] | unk[2:, 2:]
    )
    return near & (state == FREE)


def coverage(state: np.ndarray, gt_occupied: np.ndarray) -> float:
    """rho = known-free cells that are free in the ground truth / ground-truth free cells."""
    gt_free = ~gt_occupied
    n = int(np.count_nonzero(gt_free))
    if n == 0:
        return 1.0
    return float(np.count_nonzero((state == FREE) & gt_free)) / n


class WindowCounts:
    """Gamma_type counts in the (2k+1)^2 window around any cell, via integral images.

    Channels: 0 free (traversable), 1 unknown, 2 occupied (non-traversable), 3 frontier.
    Cells outside the map count as occupied: the arena is walled (a documented reading of
    Eq. (gamma), which does not say what lies past the border).
    """

    def __init__(self, state: np.ndarray, frontier: np.ndarray, k: int = 3) -> None:
        self.k = k
        rows, cols = state.shape
        p = k + 1  # one extra so that the window around an out-of-map waypoint is defined
        chans = np.zeros((4, rows + 2 * p, cols + 2 * p), dtype=np.int32)
        chans[2] = 1
        inner = (slice(None), slice(p, p + rows), slice(p, p + cols))
        chans[inner] = np.stack(
            [state == FREE, state == UNKNOWN, state == OCCUPIED, frontier]
        ).astype(np.int32)
        ii = np.zeros((4, rows + 2 * p + 1, cols + 2 * p + 1), dtype=np.int32)
        np.cumsum(np.cumsum(chans, axis=1), axis=2, out=ii[:, 1:, 1:])
        self._ii = ii
        self._p = p

    def counts(self, cells: np.ndarray) -> np.ndarray:
        """(n, 4) int counts for (n, 2) cells (which may lie one cell outside the map)."""
        i = cells[:, 0] + self._p
        j = cells[:, 1] + self._p
        k = self.k
        ii = self._ii
        return (
            ii[:, i + k + 1, j + k + 1] - ii[:, i - k, j + k + 1]
            - ii[:, i + k + 1, j - k] + ii[:, i - k, j - k]
        ).T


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
