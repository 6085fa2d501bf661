"""The classical explorers: random and nearest frontier (breadth-first search)."""

from __future__ import annotations

import numpy as np

from trailblaze.policy.explorers import wavefront as W
from trailblaze.policy.explorers.base import AgentView, Explorer
from trailblaze.policy.mapping.actions import ACTIONS, DIAGONAL, N_ACTIONS, NULL_ACTION
from trailblaze.policy.mapping.grid import FREE


class RandomExplorer(Explorer):
    """Uniform over the feasible non-null moves (the null move if none is feasible)."""

    name = "random"

    def __init__(self) -> None:
        self.rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def act(self, view: AgentView) -> int:
        ok = view.context.feasible.copy()
        ok[NULL_ACTION] = False
        choices = np.flatnonzero(ok)
        if len(choices) == 0:
            return NULL_ACTION
        return int(choices[self.rng.integers(len(choices))])


class FrontierExplorer(Explorer):
    """Nearest frontier by breadth-first search over known-free cells, same move rules.

    Path length counts moves (a diagonal is one move, as one decision). The first move of a
    shortest path is taken; ties prefer an axial move, then the lowest action index. A
    frontier cell the agent has already scanned from stays a frontier only because its unknown
    neighbours cannot be seen from it, so visited frontiers are not targets: that keeps the
    planner out of loops. With no unvisited frontier reachable it falls back to any frontier,
    then to the null move.
    """

    name = "frontier"

    def act(self, view: AgentView) -> int:
        ctx = view.context
        targets = ctx.frontier & (view.visits == 0)
        for goal in (targets, ctx.frontier):
            if not goal.any():
                continue
            dist = bfs_distance(ctx.state == FREE, goal, view.cell, view.edges)
            a = descend(dist, view.cell, ctx.feasible)
            if a is not None:
                return a
        return NULL_ACTION


_SHIFTS = [tuple(int(v) for v in ACTIONS[a]) for a in range(N_ACTIONS) if a != NULL_ACTION]


def _shift(mask: np.ndarray, di: int, dj: int) -> np.ndarray:
    """out[i + di, j + dj] = mask[i, j], zero-filled."""
    out = np.zeros_like(mask)
    r, c = mask.shape
    out[max(di, 0) : r + min(di, 0), max(dj, 0) : c + min(dj, 0)] = mask[
        max(-di, 0) : r + min(-di, 0), max(-dj, 0) : c + min(-dj, 0)
    ]
    return out


def _move_masks(
    free: np.ndarray, edges: tuple[np.ndarray, np.ndarray] | None
) -> dict[tuple[int, int], np.ndarray | None]:
    """Per move direction, the source cells from which that move is allowed (None: all).

    Without ``edges``: the corner rule for diagonals. With ``edges`` = (east_blocked,
    north_blocked) of a map with body clearance: an axial move needs its path clear, and a
    diagonal one of its two two-leg routes via a free orthogonal cell with both legs clear,
    as ``trailblaze.policy.mapping.clearance`` walks them.
    """
    if edges is None:
        return {
            (di, dj): (_shift(free, -di, 0) | _shift(free, 0, -dj)) if (di and dj) else None
            for di, dj in _SHIFTS
        }
    east, north = ~edges[0], ~edges[1]  # clear paths
    axial = {(0, 1): east, (0, -1): _shift(east, 0, 1), (1, 0): north, (-1, 0): _shift(north, 1, 0)}
    out: dict[tuple[int, int], np.ndarray | None] = dict(axial)
    for di, dj in _SHIFTS:
        if di and dj:
            # Via (i + di, j): leg (0 -> di) from s, then leg (dj) from s + (di, 0).
            via_i = axial[(di, 0)] & _shift(free & axial[(0, dj)], -di, 0)
            via_j = axial[(0, dj)] & _shift(free & axial[(di, 0)], 0, -dj)
            out[(di, dj)] = via_i | via_j
    return out


def bfs_distance(
    free: np.ndarray,
    goal: np.ndarray,
    stop_at: tuple[int, int] | None = None,
    edges: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Moves from every free cell to the nearest goal cell (int32; -1 where unreachable).

    Multi-source wavefront over free cells with the safety filter's move rules (a diagonal
    needs a free orthogonal neighbour; with ``edges``, the body-clearance paths of
    ``_move_masks``); the rules are symmetric, so this is also the distance from a cell to the
    goals. Stops early once ``stop_at`` is reached. Runs ``wavefront.wavefront`` (compiled;
    the same array) unless ``wavefront.ENABLED`` is False.
    """
    if W.ENABLED:
        si, sj = (-1, -1) if stop_at is None else (int(stop_at[0]), int(stop_at[1]))
        if edges is None:
            return W.wavefront(free, goal, si, sj, False, free, free)
        return W.wavefront(free, goal, si, sj, True, ~edges[0], ~edges[1])
    dist = np.full(free.shape, -1, dtype=np.int32)
    front = goal & free
    dist[front] = 0
    seen = front.copy()
    corner = _move_masks(free, edges)
    d = 0
    while front.any():
        if stop_at is not None and seen[stop_at]:
            break
        d += 1
        new = np.zeros_like(front)
        for di, dj in _SHIFTS:
            ok = corner[(di, dj)]
            new |= _shift(front if ok is None else front & ok, di, dj)
        new &= free & ~seen
        dist[new] = d
        seen |= new
        front = new
    return dist


def descend(dist: np.ndarray, cell: tuple[int, int], feasible: np.ndarray) -> int | None:
    """First move of a shortest path down ``dist`` from ``cell``; None if unreachable.

    If ``cell`` itself is unreachable (with body clearance a cell can have every path out
    blocked for planning while the filter still lets the robot leave it, see
    ``policy.mapping.clearance``), the feasible move to the neighbour nearest a goal is taken.
    """
    here = dist[cell]
    best, best_d = None, None
    for a in range(N_ACTIONS):
        if a == NULL_ACTION or not feasible[a]:
            continue
        i, j = cell[0] + ACTIONS[a][0], cell[1] + ACTIONS[a][1]
        v = dist[i, j]
        if v < 0:
            continue
        if best_d is None or v < best_d or (v == best_d and DIAGONAL[best] and not DIAGONAL[a]):
            best, best_d = a, int(v)
    if best is None or (here > 0 and best_d >= here):
        return None
    return best
