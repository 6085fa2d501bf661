"""Tour planner: a travelling-salesman order over frontier clusters, re-planned on change.

The exploration planners of record (FUEL, TARE) do not pick the next frontier alone: they
order all of them into one tour and follow its first leg, so the robot clears the small
pockets it passes instead of coming back for them. ``TourExplorer`` does that on the grid:

1. goals: the frontier cells not visited yet that a path reaches (all frontiers if none);
2. clusters: their 8-connected groups, each cut by a grid of tiles ``cluster_extent`` cells
   wide;
3. a viewpoint per cluster (next-best-view): among the reachable, unvisited known-free
   cells within ``standoff`` cells of the cluster, the one minimising d - lambda * g (d:
   moves from the agent; g: the unknown cells a LiDAR scan from there would see on the
   current map, occupied cells occluding and unknown ones transparent,
   ``policy.mapping.gain.visible_unknown``), so the robot need not stand on the frontier to
   see past it; the cluster's information gain is its viewpoint's g; a cluster no viewpoint
   sees into (a frontier on an obstacle's unseen inside) waits until no other is left.
   ``gain="disc", standoff=0, lam=0.15`` is the first tour planner: viewpoints on the
   frontier cells, g the unknown cells within range (``unknown_within``, no line of sight);
4. the order: an open-path TSP from the agent's cell through the viewpoints of the
   ``max_nodes`` nearest clusters (path lengths by the planners' wavefront over known free
   cells), solved by OR-Tools (``policy/explorers/tsp.py``); with ``prize`` > 0 a cluster
   may be left out at a penalty of ``prize`` x its gain (a prize-collecting tour);
5. the move: the first of a shortest path to the tour's first viewpoint.

Re-planned when the target is reached or stops being a goal, and otherwise at most every
``replan`` decisions while the goal cells change; in between the last plan's first viewpoint
stays the target. Parameters tuned on training worlds only (docs/EXPLORATION.md).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from trailblaze.policy.explorers.base import AgentView, Explorer
from trailblaze.policy.explorers.classical import bfs_distance, descend
from trailblaze.policy.explorers.tsp import open_path
from trailblaze.policy.explorers.utility import (
    DEFAULT_RANGE_M,
    _from_feasible_neighbours,
    unknown_within,
)
from trailblaze.policy.mapping.actions import NULL_ACTION
from trailblaze.policy.mapping.gain import visible_unknown
from trailblaze.policy.mapping.grid import FREE, UNKNOWN

# Tuned on training worlds 0-9 (nominal, steps to 95 %; docs/EXPLORATION.md, "Tuning").
DEFAULT_EXTENT = 9
"""Tile width that cuts the frontier groups into clusters, cells."""
DEFAULT_MAX_NODES = 16
"""Clusters in one TSP: the nearest ones by path length (keeps a plan to a few ms)."""
DEFAULT_REPLAN = 8
"""Decisions between re-plans while the target stays a goal and the goal cells change (1:
at every change); reaching the target or losing it re-plans at once."""
DEFAULT_PRIZE = 0.3
"""Penalty, in moves per unit of gain, for leaving a cluster out of the tour (0: every
cluster is in)."""

DEFAULT_TOUR_LAMBDA = 0.3
"""lambda, moves per unit of (ray-cast) gain in a viewpoint's d - lambda g (screened on
training worlds 0-19: 0.3 over utility's 0.15)."""
DEFAULT_GAIN = "rays"
"""The information gain: visible unknown cells (screened on training worlds 0-19)."""
DEFAULT_STANDOFF = 2
"""Viewpoints up to this many cells (either way) from their cluster."""

GAINS = ("disc", "rays")
"""Information-gain terms ``tour`` can use (``gain``)."""

_EIGHT = np.ones((3, 3), dtype=bool)


def frontier_clusters(goal: np.ndarray, extent: int) -> list[np.ndarray]:
    """The goal cells' 8-connected groups, each cut by a grid of ``extent`` x ``extent``
    tiles (so no cluster spans more than ``extent`` cells either way); each a (k, 2) array
    of cells, ordered by (group, tile)."""
    labels, n = ndimage.label(goal, structure=_EIGHT)
    if n == 0:
        return []
    ii, jj = np.nonzero(labels)
    tiles_per_row = -(-goal.shape[1] // extent)
    key = (labels[ii, jj].astype(np.int64) * (tiles_per_row * (-(-goal.shape[0] // extent)))
           + (ii // extent) * tiles_per_row + jj // extent)
    order = np.argsort(key, kind="stable")
    key, cells = key[order], np.stack([ii[order], jj[order]], axis=1)
    bounds = np.flatnonzero(np.diff(key)) + 1
    return np.split(cells, bounds)


class TourExplorer(Explorer):
    """Frontier clusters with their information gain, visited in an open-path TSP order from
    the agent's cell (module docstring). Same move rules, paths and fallbacks as
    ``utility``: visited frontiers are no goals while unvisited ones remain; with none
    reachable, any frontier; with none, the null move."""

    name = "tour"

    def __init__(self, cluster_extent: int = DEFAULT_EXTENT, lam: float = DEFAULT_TOUR_LAMBDA,
                 max_nodes: int = DEFAULT_MAX_NODES, prize: float = DEFAULT_PRIZE,
                 replan: int = DEFAULT_REPLAN, range_m: float = DEFAULT_RANGE_M,
                 first_gain: float = 0.0, gain: str = DEFAULT_GAIN,
                 standoff: int = DEFAULT_STANDOFF) -> None:
        if int(cluster_extent) < 1:
            raise ValueError(f"tour cluster_extent must be >= 1 cell, got {cluster_extent}")
        if not lam >= 0:
            raise ValueError(f"tour lambda must be >= 0, got {lam}")
        if int(max_nodes) < 1:
            raise ValueError(f"tour max_nodes must be >= 1, got {max_nodes}")
        if not prize >= 0:
            raise ValueError(f"tour prize must be >= 0, got {prize}")
        if int(replan) < 1:
            raise ValueError(f"tour replan must be >= 1 decision, got {replan}")
        if not range_m > 0:
            raise ValueError(f"tour gain range must be > 0 m, got {range_m}")
        if not first_gain >= 0:
            raise ValueError(f"tour first_gain must be >= 0, got {first_gain}")
        if gain not in GAINS:
            raise ValueError(f"tour gain must be one of {', '.join(GAINS)}, got {gain!r}")
        if int(standoff) < 0:
            raise ValueError(f"tour standoff must be >= 0 cells, got {standoff}")
        self.cluster_extent = int(cluster_extent)
        self.lam = float(lam)
        self.max_nodes = int(max_nodes)
        self.prize = float(prize)
        self.replan = int(replan)
        self.range_m = float(range_m)
        self.first_gain = float(first_gain)
        """Moves per unit of gain taken off the first leg (0: plain path lengths; screened
        on training worlds, docs/EXPLORATION.md: worse than 0)."""
        self.gain = str(gain)
        """"disc": unknown cells within range (``unknown_within``); "rays": the unknown
        cells a scan from the cell would see on the current map (``visible_unknown``)."""
        self.standoff = int(standoff)
        """0: viewpoints are the cluster's frontier cells; k > 0: any reachable, unvisited
        known-free cell within k cells (either way) of the cluster, chosen by d - lambda g
        (a next-best-view viewpoint: it need not stand on the frontier to see past it)."""
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        self._key: bytes | None = None
        self._target: tuple[int, int] | None = None
        self.tour: list[tuple[int, int]] = []
        """The viewpoints of the current plan, in visiting order (the first is the target)."""
        self.gains: list[int] = []
        """Each viewpoint's information gain (``gain``'s count of unknown cells), tour order."""
        self.plans = 0
        """TSPs solved this episode."""
        self._age = 0

    def plan(self, view: AgentView) -> tuple[int, int] | None:
        """The target viewpoint: the first of the current tour (re-planned when the goal
        cells changed); None when no frontier is reachable."""
        ctx = view.context
        free = ctx.state == FREE
        src = free.copy()
        src[view.cell] = True  # the wavefront leaves the agent's cell even if nav marks it
        start = np.zeros_like(free)
        start[view.cell] = True
        d_agent = bfs_distance(src, start, None, view.edges)
        if not (ctx.frontier & (d_agent >= 0)).any():
            d_agent = _from_feasible_neighbours(view, src)
        reach = d_agent >= 0
        goal = ctx.frontier & (view.visits == 0) & reach
        if not goal.any():
            goal = ctx.frontier & reach
        if not goal.any():
            self._key, self._target, self.tour, self.gains = None, None, [], []
            return None
        key = np.packbits(goal).tobytes()
        self._age += 1
        radius = self.range_m / view.map.grid.resolution
        ok = goal
        if self.standoff > 0:  # viewpoints: unvisited known-free cells a path reaches
            ok = goal | (free & reach & (view.visits == 0))
        if (self._target is not None and ok[self._target] and self._target != view.cell
                and (key == self._key or self._age < self.replan)
                and self._sees(view, self._target, radius)):
            return self._target
        self._age = 0
        if self.standoff > 0:
            ok = ok & ndimage.binary_dilation(goal, _EIGHT, iterations=self.standoff)
        if self.gain == "rays":
            gain = np.zeros(goal.shape, dtype=np.int32)
            cand = np.argwhere(ok)
            gain[cand[:, 0], cand[:, 1]] = visible_unknown(view.map.state, cand, radius)
        else:
            gain = unknown_within(ctx.state == UNKNOWN, radius)
        vps, gs, ds = [], [], []
        for cells in frontier_clusters(goal, self.cluster_extent):
            if self.standoff > 0:
                near_c = np.zeros_like(goal)
                near_c[cells[:, 0], cells[:, 1]] = True
                near_c = ndimage.binary_dilation(near_c, _EIGHT, iterations=self.standoff) & ok
                more = np.argwhere(near_c)
                if gain[more[:, 0], more[:, 1]].max() > 0:
                    cells = more
            d = d_agent[cells[:, 0], cells[:, 1]].astype(float)
            g = gain[cells[:, 0], cells[:, 1]]
            cost = d - self.lam * g
            if self.gain == "rays":  # a viewpoint that sees nothing only if none sees more
                cost = cost + 1e6 * (g == 0)
            k = int(np.lexsort((d, cost))[0])
            vps.append((int(cells[k, 0]), int(cells[k, 1])))
            gs.append(int(g[k]))
            ds.append(int(d[k]))
        if self.gain == "rays" and max(gs) > 0:  # blind frontiers wait for the last
            vps, gs, ds = zip(*[c for c in zip(vps, gs, ds, strict=True) if c[1] > 0],
                              strict=True)
        near = np.argsort(np.asarray(ds), kind="stable")[: self.max_nodes]
        vps = [vps[k] for k in near]
        gs = [gs[k] for k in near]
        n = len(vps)
        dist = np.zeros((n + 1, n + 1), dtype=np.int64)
        dist[0, 1:] = dist[1:, 0] = [ds[k] for k in near]
        for a in range(n):
            mask = np.zeros_like(free)
            mask[vps[a]] = True
            da = bfs_distance(src, mask, None, view.edges)
            for b in range(n):
                if b != a:
                    dist[a + 1, b + 1] = da[vps[b]]
        dist[1:, 0] = 0  # the path never returns to the start
        pen = None
        if self.prize > 0:
            pen = np.concatenate([[0], np.rint(self.prize * np.asarray(gs))]).astype(np.int64)
        if self.first_gain > 0:  # first leg d - first_gain * g, all costs in tenths of a move
            d0 = dist[0, 1:] - self.first_gain * np.asarray(gs, float)
            dist = np.where(dist < 0, -1, 10 * dist)
            dist[0, 1:] = np.rint(10 * (d0 - d0.min() + 1))
            pen = None if pen is None else 10 * pen
        order = open_path(dist, pen)
        self.plans += 1
        if not order:  # every cluster left out: the one of least d - lambda * g
            order = [int(np.argmin([ds[k] - self.lam * g for k, g in zip(near, gs,
                                                                          strict=True)])) + 1]
        self.tour = [vps[k - 1] for k in order]
        self.gains = [gs[k - 1] for k in order]
        self._target = self.tour[0]
        self._key = key
        return self._target

    def _sees(self, view: AgentView, cell: tuple[int, int], radius: float) -> bool:
        """Whether a scan from ``cell`` would still show an unknown cell (ray gain > 0)."""
        if self.gain != "rays":
            return True
        return bool(visible_unknown(view.map.state, np.array([cell]), radius)[0] > 0)

    def act(self, view: AgentView) -> int:
        ctx = view.context
        target = self.plan(view)
        if target is None:
            return NULL_ACTION
        mask = np.zeros(ctx.state.shape, dtype=bool)
        mask[target] = True
        dist = bfs_distance(ctx.state == FREE, mask, view.cell, view.edges)
        a = descend(dist, view.cell, ctx.feasible)
        return NULL_ACTION if a is None else a
