"""The safety filter sigma of Eq. (safety_filter): infeasible moves become the closest feasible.

Feasible (the set A^f_t), on the agent's map: the target cell is inside the map and known
free; a diagonal move also needs at least one of its two orthogonal neighbours (the cells
(i + di, j) and (i, j + dj)) inside the map and known free, so the move cannot cut a corner.

Decisions the paper leaves open, fixed here:
* The null action (0, 0) is always feasible: standing still cannot collide. It is never a
  substitute for a non-null move while any non-null move is feasible (its cosine similarity
  with anything is undefined); it is the result only when no move at all is feasible.
* Ties in cosine similarity (e.g. both diagonals beside a blocked axial move) go to the
  lowest action index (``trailblaze.policy.mapping.actions``), so the filter is deterministic.
"""

from __future__ import annotations

import numpy as np

from trailblaze.policy.mapping.actions import COSINE, NULL_ACTION
from trailblaze.policy.mapping.grid import FREE


def feasible_actions(state: np.ndarray, cell: tuple[int, int]) -> np.ndarray:
    """Bool (9,) mask of feasible moves from ``cell`` on the tri-state map ``state``."""
    rows, cols = state.shape
    i, j = int(cell[0]), int(cell[1])
    # Scalar look-ups: nine cells, cheaper than any vectorized form.
    free = [
        0 <= i + di < rows and 0 <= j + dj < cols and state[i + di, j + dj] == FREE
        for di in (-1, 0, 1)
        for dj in (-1, 0, 1)
    ]
    out = np.array(free, dtype=bool)
    # A diagonal (di, dj) also needs (di, 0) (index 3*(di+1)+1) or (0, dj) (index 3+(dj+1)).
    out[0] &= free[1] or free[3]
    out[2] &= free[1] or free[5]
    out[6] &= free[7] or free[3]
    out[8] &= free[7] or free[5]
    out[NULL_ACTION] = True
    return out


def filter_action(a_pi: int, feasible: np.ndarray) -> int:
    """a_sigma: ``a_pi`` if feasible, else the feasible move of largest cosine similarity."""
    if feasible[a_pi]:
        return int(a_pi)
    score = np.where(feasible, COSINE[a_pi], -np.inf)
    score[NULL_ACTION] = -np.inf
    best = int(np.argmax(score))  # argmax returns the lowest index among ties
    if not np.isfinite(score[best]):
        return NULL_ACTION
    return best


def safety_filter(state: np.ndarray, cell: tuple[int, int], a_pi: int) -> tuple[int, bool]:
    """(a_sigma, intervened) for the policy's move ``a_pi`` from ``cell``."""
    a_sigma = filter_action(int(a_pi), feasible_actions(state, cell))
    return a_sigma, a_sigma != int(a_pi)
