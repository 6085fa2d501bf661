"""Utility (information-gain) frontier: the frontier minimising path length - lambda x gain."""

from __future__ import annotations

import numpy as np

from trailblaze.policy.explorers.base import AgentView, Explorer
from trailblaze.policy.explorers.classical import bfs_distance, descend
from trailblaze.policy.mapping.actions import ACTIONS, NULL_ACTION
from trailblaze.policy.mapping.gain import unknown_within
from trailblaze.policy.mapping.grid import FREE, UNKNOWN

DEFAULT_LAMBDA = 0.15
"""lambda, moves per unknown cell: tuned on training worlds 0-19 (``scripts/tune_baselines.py``)."""
DEFAULT_RANGE_M = 5.0
"""Radius of the gain disc: the grid world's LiDAR range l = 5 m."""


class UtilityFrontierExplorer(Explorer):
    """Information-gain frontier: go to the frontier f minimising d(f) - lambda * g(f).

    d(f): moves from the agent to f by the nearest-frontier planner's BFS (``bfs_distance``:
    the safety filter's move rules, body-clearance paths where the map has a clearance).
    g(f): unknown cells within ``range_m`` of f (``unknown_within``; no line-of-sight test).
    Ties: the shorter path, then row-major cell order. The move is the first of a shortest
    path to that frontier (``descend``: axial before diagonal, then lowest action index).
    Visited frontiers are no targets, as for nearest frontier; with none reachable, any
    frontier; with none, the null move. ``lam`` = 0 is nearest frontier's goal choice.
    With body clearance a cell can have every path out blocked for planning while the filter
    still lets the robot leave it (``descend``); when no frontier is reachable from the
    agent's cell, paths start at the neighbours the filter allows, one move away.
    """

    name = "utility"

    def __init__(self, lam: float = DEFAULT_LAMBDA, range_m: float = DEFAULT_RANGE_M) -> None:
        if not lam >= 0:
            raise ValueError(f"utility lambda must be >= 0, got {lam}")
        if not range_m > 0:
            raise ValueError(f"utility gain range must be > 0 m, got {range_m}")
        self.lam = float(lam)
        self.range_m = float(range_m)

    def goal(self, view: AgentView) -> tuple[tuple[int, int], int] | None:
        """The chosen frontier cell and its path length d, or None when none is reachable."""
        ctx = view.context
        free = ctx.state == FREE
        src = free.copy()
        src[view.cell] = True  # so the wavefront leaves the agent's cell even if nav marks it
        start = np.zeros_like(free)
        start[view.cell] = True
        d_agent = None
        gain = None
        for goal in (ctx.frontier & (view.visits == 0), ctx.frontier):
            if not goal.any():
                continue
            if d_agent is None:
                d_agent = bfs_distance(src, start, None, view.edges)
                if not (ctx.frontier & (d_agent >= 0)).any():
                    d_agent = _from_feasible_neighbours(view, src)
            cand = np.flatnonzero(goal & (d_agent >= 0))
            if len(cand) == 0:
                continue
            d = d_agent.ravel()[cand]
            cost = d.astype(float)
            if self.lam > 0:
                if gain is None:
                    radius = self.range_m / view.map.grid.resolution
                    gain = unknown_within(ctx.state == UNKNOWN, radius).ravel()
                cost = cost - self.lam * gain[cand]
            k = np.lexsort((cand, d, cost))[0]  # last key first: cost, then d, then index
            cols = free.shape[1]
            return (int(cand[k] // cols), int(cand[k] % cols)), int(d[k])
        return None

    def act(self, view: AgentView) -> int:
        ctx = view.context
        g = self.goal(view)
        if g is None:
            return NULL_ACTION
        mask = np.zeros(ctx.state.shape, dtype=bool)
        mask[g[0]] = True
        dist = bfs_distance(ctx.state == FREE, mask, view.cell, view.edges)
        a = descend(dist, view.cell, ctx.feasible)
        return NULL_ACTION if a is None else a


def _from_feasible_neighbours(view: AgentView, src: np.ndarray) -> np.ndarray:
    """Moves from the agent to every cell through the neighbours the filter allows (one
    move, then the planner's wavefront); the agent's cell 0, -1 where unreachable."""
    ctx = view.context
    rows, cols = src.shape
    first = np.zeros_like(src)
    for a in np.flatnonzero(ctx.feasible):
        i, j = view.cell[0] + ACTIONS[a][0], view.cell[1] + ACTIONS[a][1]
        if a != NULL_ACTION and 0 <= i < rows and 0 <= j < cols:
            first[i, j] = True
    d = bfs_distance(src, first, None, view.edges)
    d = np.where(d >= 0, d + 1, -1).astype(np.int32)
    d[view.cell] = 0
    return d
