"""An example plugin explorer: step where the most unknown cells are, else toward a frontier.

Uses only the view's public fields (docs/PLUGINS.md). Name it
``trailblaze.policy.explorers.examples.greedy_unknown:GreedyUnknown`` or, from a source
checkout, ``policy/explorers/examples/greedy_unknown.py:GreedyUnknown``.
"""

from __future__ import annotations

from collections import deque

import numpy as np

NULL_MOVE = 4
"""Move index of (0, 0): stay."""


class GreedyUnknown:
    """Among the feasible moves to a cell not visited yet, the one whose target has the most
    unknown cells within ``radius`` (ties: a random pick); when none sees any, the feasible
    move that shortens the walk to the nearest unvisited frontier (else any frontier; ties:
    fewer visits, then random); with no frontier reachable, a random feasible move.

    Visited cells are not greedy targets: unknown cells inside an obstacle stay unknown
    forever and would hold the robot beside it."""

    def __init__(self, radius: int = 2) -> None:
        self.radius = radius
        self.rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng  # all randomness from the harness's generator: runs are reproducible

    def act(self, view) -> int:
        moves = [a for a in np.flatnonzero(view.feasible) if a != NULL_MOVE]
        if not moves:
            return NULL_MOVE
        targets = [(view.cell[0] + int(view.moves[a][0]), view.cell[1] + int(view.moves[a][1]))
                   for a in moves]
        unknown = np.array([self._unknown_near(view.state, t) if view.visits[t] == 0 else 0
                            for t in targets])
        if unknown.max() > 0:
            return self._pick(view, moves, targets, unknown == unknown.max())
        for goal in (view.frontier & (view.visits == 0), view.frontier):
            dist = _distance_to(view.state, goal)
            d = np.array([dist[t] for t in targets])
            if np.isfinite(d).any():
                return self._pick(view, moves, targets, d == d.min())
        return int(moves[self.rng.integers(len(moves))])

    def _unknown_near(self, state: np.ndarray, cell: tuple[int, int]) -> int:
        r = self.radius
        i, j = cell
        window = state[max(i - r, 0) : i + r + 1, max(j - r, 0) : j + r + 1]
        return int(np.count_nonzero(window == -1))

    def _pick(self, view, moves: list, targets: list, best: np.ndarray) -> int:
        """A random one of the ``best`` moves whose target was visited least."""
        visits = np.array([view.visits[t] for t in targets])
        best = best & (visits == visits[best].min())
        choices = [a for a, b in zip(moves, best, strict=True) if b]
        return int(choices[self.rng.integers(len(choices))])


def _distance_to(state: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Moves from each free cell to the nearest ``goal`` cell over free cells (inf: none)."""
    dist = np.full(state.shape, np.inf)
    queue = deque()
    for cell in zip(*np.nonzero(goal), strict=True):
        dist[cell] = 0
        queue.append(cell)
    rows, cols = state.shape
    while queue:
        i, j = queue.popleft()
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                n = (i + di, j + dj)
                if 0 <= n[0] < rows and 0 <= n[1] < cols and state[n] == 0 and dist[n] == np.inf:
                    dist[n] = dist[i, j] + 1
                    queue.append(n)
    return dist
