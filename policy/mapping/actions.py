"""The 9 high-level moves A = {(di, dj) | di, dj in {-1, 0, 1}} and their fixed indices.

Action index ``a = 3 * (di + 1) + (dj + 1)``: 0 = (-1,-1), 1 = (-1,0), ..., 4 = (0,0) the
null action, ..., 8 = (1,1). Waypoint node k of the exploration graph is always action k.
"""

from __future__ import annotations

import numpy as np

ACTIONS = np.array([(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1)], dtype=np.int64)
"""(9, 2) array of (di, dj); rows are action indices."""
N_ACTIONS = 9
NULL_ACTION = 4
DIAGONAL = np.all(ACTIONS != 0, axis=1)
"""Bool (9,): diagonal moves."""


def action_index(di: int, dj: int) -> int:
    """Index of the move (di, dj)."""
    if di not in (-1, 0, 1) or dj not in (-1, 0, 1):
        raise ValueError(f"not a neighbour move: ({di}, {dj})")
    return 3 * (di + 1) + (dj + 1)


def _cosine_table() -> np.ndarray:
    v = ACTIONS.astype(float)
    n = np.linalg.norm(v, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = (v @ v.T) / (n[:, None] * n[None, :])
    return np.nan_to_num(c, nan=-np.inf)


COSINE = _cosine_table()
"""(9, 9) cosine similarity between moves; -inf where either is the null action."""
