"""MMPF: the multi-target potential-field frontier explorer of SMMR-Explore / Explore-Bench."""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, shortest_path

from trailblaze.policy.explorers.base import AgentView, Explorer
from trailblaze.policy.explorers.classical import (
    _SHIFTS,
    _move_masks,
    _shift,
    bfs_distance,
    descend,
)
from trailblaze.policy.mapping.actions import NULL_ACTION
from trailblaze.policy.mapping.grid import FREE

DEFAULT_K_ATTRACT = 10.0
"""Attraction gain K_ATTRACT (Explore-Bench: 1); tuned on training worlds 0-19."""
DEFAULT_LINK = 2
"""Frontier cells closer than this (L1, cells) share a cluster (Explore-Bench: 3; tuned: 2)."""
DEFAULT_RIVER = 5.0
"""Penalty per earlier visit of a cell on the planned path (Explore-Bench: 5)."""


def move_graph(free: np.ndarray, edges: tuple[np.ndarray, np.ndarray] | None) -> csr_matrix:
    """Directed graph of the moves ``bfs_distance`` allows between free cells (row-major ids)."""
    rows, cols = free.shape
    masks = _move_masks(free, edges)
    src, dst = [], []
    for di, dj in _SHIFTS:
        ok = masks[(di, dj)]
        s = free & _shift(free, -di, -dj)  # source free and target (i + di, j + dj) free
        if ok is not None:
            s &= ok
        i = np.flatnonzero(s)
        src.append(i)
        dst.append(i + di * cols + dj)
    src_a, dst_a = np.concatenate(src), np.concatenate(dst)
    n = rows * cols
    return csr_matrix((np.ones(len(src_a), np.int8), (src_a, dst_a)), shape=(n, n))


def clusters(cells: np.ndarray, link: int) -> np.ndarray:
    """(F,) cluster label of each (F, 2) cell: single linkage, L1 distance < ``link``."""
    if len(cells) == 0:
        return np.zeros(0, dtype=np.int64)
    l1 = np.abs(cells[:, None, :] - cells[None, :, :]).sum(axis=2)
    _, labels = connected_components(csr_matrix(l1 < link), directed=False)
    return labels


def cluster_centres(cells: np.ndarray, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per cluster, the member nearest (L1) its mean (first in row-major order on ties) and
    its size (the information gain of MMPF). Clusters ordered by label."""
    n = int(labels.max()) + 1 if len(labels) else 0
    size = np.bincount(labels, minlength=n)
    mean = np.stack([np.bincount(labels, cells[:, k], n) for k in (0, 1)], axis=1) / size[:, None]
    dev = np.abs(cells - mean[labels]).sum(axis=1)
    order = np.lexsort((np.arange(len(cells)), dev, labels))  # by label, deviation, order
    first = order[np.r_[0, np.flatnonzero(np.diff(labels[order])) + 1]]
    return cells[first], size


class MMPFExplorer(Explorer):
    """Multi-target potential field (Yu et al., SMMR-Explore, ICRA 2021; Explore-Bench's
    ``mmpf_node``), one robot.

    Every decision: cluster the unvisited frontier cells (single linkage, L1 < ``link``),
    take each cluster's member nearest its mean as its centre c_j and its size as gain g_j;
    wavefront distances d_j from each centre over the move graph; potential
    U(q) = -k_attract * sum_{j: d_j(q) >= 1} g_j / d_j(q). Plan by steepest descent of U
    from the agent over neighbouring cells, adding ``river`` per earlier occurrence of a
    cell on the planned path, until a centre is reached or no neighbour is lower; the end of
    that path is the goal, and the move is the first of a shortest path to it (the
    navigation stack's part in Explore-Bench). Readings for the grid interface:
    docs/EXPLORER.md.
    """

    name = "mmpf"

    def __init__(self, k_attract: float = DEFAULT_K_ATTRACT, link: int = DEFAULT_LINK,
                 river: float = DEFAULT_RIVER) -> None:
        if not k_attract > 0:
            raise ValueError(f"mmpf k_attract must be > 0, got {k_attract}")
        if int(link) < 1:
            raise ValueError(f"mmpf link must be >= 1, got {link}")
        if not river >= 0:
            raise ValueError(f"mmpf river must be >= 0, got {river}")
        self.k_attract, self.link, self.river = float(k_attract), int(link), float(river)

    def field(self, view: AgentView) -> tuple[np.ndarray, np.ndarray] | None:
        """(potential (rows, cols), +inf off the reachable cells; (C, rows, cols) distances
        from the centres, -1 where unreachable), or None without a frontier."""
        ctx = view.context
        goal = ctx.frontier & (view.visits == 0)
        if not goal.any():
            goal = ctx.frontier
        if not goal.any():
            return None
        cells = np.argwhere(goal)
        centres, gain = cluster_centres(cells, clusters(cells, self.link))
        free = ctx.state == FREE
        cols = free.shape[1]
        g = move_graph(free, view.edges)
        ids = centres[:, 0] * cols + centres[:, 1]
        d = shortest_path(g, method="D", unweighted=True, indices=ids)
        d = d.reshape(len(centres), *free.shape)
        # Explore-Bench's targets are the unknown side of the boundary, one move past our
        # (free) frontier cells: its distance is ours + 1, finite at the centre itself.
        terms = np.where(np.isfinite(d), gain[:, None, None] / (d + 1.0), 0.0)
        u = -self.k_attract * terms.sum(axis=0)
        u[~np.isfinite(d).any(axis=0)] = np.inf  # reached by no wavefront
        return u, np.where(np.isfinite(d), d, -1).astype(np.int32)

    def plan(self, view: AgentView) -> list[tuple[int, int]] | None:
        """The descent path from the agent (its first cell), or None without a frontier."""
        f = self.field(view)
        if f is None:
            return None
        u, d = f
        ctx = view.context
        free = ctx.state == FREE
        rows, cols = free.shape
        masks = _move_masks(free, view.edges)
        reached = (d == 0).any(axis=0)
        path = [view.cell]
        count = {view.cell: 1}
        seen = view.visits  # the robot's own trail counts as path too (docs/EXPLORER.md)
        current = u[view.cell] + self.river * (seen[view.cell] - 1)
        for step in range(rows * cols):
            i, j = path[-1]
            if reached[i, j]:
                break
            best, best_u, best_diag = None, np.inf, True
            for di, dj in _SHIFTS:  # the 8 neighbours, action order (axial first on ties)
                a, b = i + di, j + dj
                if not (0 <= a < rows and 0 <= b < cols) or not free[a, b]:
                    continue
                if step == 0:
                    if not ctx.feasible[3 * (di + 1) + dj + 1]:
                        continue
                elif masks[(di, dj)] is not None and not masks[(di, dj)][i, j]:
                    continue
                v = u[a, b] + self.river * (count.get((a, b), 0) + seen[a, b])
                if not np.isfinite(v):
                    continue
                if v < best_u or (v == best_u and best_diag and di * dj == 0):
                    best, best_u, best_diag = (a, b), v, di * dj != 0
            if best is None or not best_u < current:
                break  # a local minimum: Explore-Bench's planner stalls there too
            path.append(best)
            count[best] = count.get(best, 0) + 1
            current = best_u
        return path

    def act(self, view: AgentView) -> int:
        path = self.plan(view)
        if path is None:
            return NULL_ACTION
        ctx = view.context
        free = ctx.state == FREE
        goal = np.zeros(free.shape, dtype=bool)
        if len(path) > 1:
            goal[path[-1]] = True
        else:  # stalled where it stands: head for the nearest unvisited frontier instead
            goal = ctx.frontier & (view.visits == 0)
            if not goal.any():
                goal = ctx.frontier
        dist = bfs_distance(free, goal, view.cell, view.edges)
        a = descend(dist, view.cell, ctx.feasible)
        return NULL_ACTION if a is None else a
