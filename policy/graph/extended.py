"""Trailblaze's extended exploration graph: path distances over known-free cells and memory.

Same node layout and keys as ``policy.graph.paper.GraphBuilder`` (node k is action k, then the
frontier nodes), with obstacles taken into account and a little memory:

* Distances are shortest-path move counts over known-free cells under the safety filter's
  move rules (a diagonal needs a free orthogonal neighbour): one shortest-path tree from the
  agent and one multi-source distance field from the target frontiers, both in C
  (``scipy.sparse.csgraph``).
* Each frontier is joined to the waypoint where its shortest path from the agent begins
  (the waypoint with the smallest path distance to it, ties to the lowest action index), not
  to its Euclidean-nearest waypoint; the edge carries [Euclidean, path] distance / 10.
  Frontiers the agent cannot reach keep the paper's Euclidean rule and a path attribute of
  ``UNREACHABLE``.
* When capped, the frontiers kept are the nearest by path distance.
* Extra waypoint features: path distance to the nearest target frontier (unvisited ones, as
  ``FrontierExplorer`` picks them), its change relative to the agent's cell (the sign tells
  whether the move gets closer), the best gain/distance (unknown cells around a frontier over
  its path distance + 1) among frontiers reached through it, and how many are attached.
* Memory: log visit count of the node's cell and the visited share of its (2k+1)^2 window.

All added features lie in [0, 1]; distances are divided by ``DIST_SCALE`` and clipped.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from trailblaze.policy.graph.paper import (
    _WP_DIST,
    N_WAYPOINT_EDGES,
    ExplorationGraph,
    GraphBuilder,
    MapContext,
    edge_arrays,
)
from trailblaze.policy.mapping.actions import ACTIONS, N_ACTIONS, NULL_ACTION
from trailblaze.policy.mapping.grid import FREE

DIST_SCALE = 64.0
"""Path distances (moves) are divided by this and clipped to [0, 1]."""
EDGE_SCALE = 10.0
"""Edge attributes are distances in cells divided by this."""
UNREACHABLE = 2.0 * DIST_SCALE / EDGE_SCALE
"""Path edge attribute of a frontier that cannot be reached over known-free cells."""
EXTRA_FEATURES = (
    "path_to_target",
    "path_delta",
    "best_gain",
    "n_attached",
    "log_visits",
    "visited_share",
    "visited_frontier",
)
N_FEATURES = 8 + len(EXTRA_FEATURES)
# Undirected neighbour offsets: each pair of cells once.
_HALF = ((0, 1), (1, 0), (1, 1), (1, -1))


# Neighbour order of a CSR row: the four offsets of _HALF, then their opposites.
_ROW_OFFSETS = _HALF + tuple((-di, -dj) for di, dj in _HALF)
_TEMPLATES: dict[tuple[int, int], np.ndarray] = {}


def free_graph(state: np.ndarray) -> csr_matrix:
    """Moves between known-free cells (flat indices, both directions), filter move rules.

    Row i lists i's neighbours in ``_ROW_OFFSETS`` order; a diagonal needs a free
    orthogonal neighbour (the corner rule).
    """
    rows, cols = state.shape
    n = rows * cols
    free = np.zeros((rows + 2, cols + 2), dtype=bool)
    free[1:-1, 1:-1] = state == FREE
    centre = free[1:-1, 1:-1]
    valid = np.empty((len(_ROW_OFFSETS), rows, cols), dtype=bool)
    for k, (di, dj) in enumerate(_ROW_OFFSETS):
        np.logical_and(centre, free[1 + di : rows + 1 + di, 1 + dj : cols + 1 + dj], out=valid[k])
        if di and dj:
            valid[k] &= free[1 + di : rows + 1 + di, 1 : cols + 1] | free[
                1 : rows + 1, 1 + dj : cols + 1 + dj]
    nbr = _TEMPLATES.get(state.shape)
    if nbr is None:
        off = np.array([di * cols + dj for di, dj in _ROW_OFFSETS], dtype=np.int32)
        nbr = _TEMPLATES[state.shape] = (np.arange(n, dtype=np.int32)[:, None] + off).ravel()
    # Positions (node * 8 + k) of the valid moves, in row-major order: CSR order.
    pos = np.flatnonzero(np.ascontiguousarray(valid.reshape(len(_ROW_OFFSETS), n).T))
    indices = nbr[pos]
    indptr = np.zeros(n + 1, dtype=np.int32)
    np.cumsum(np.bincount(pos // len(_ROW_OFFSETS), minlength=n), out=indptr[1:])
    return csr_matrix((np.ones(len(indices)), indices, indptr), shape=(n, n))


def first_moves(pred: np.ndarray, root: int) -> np.ndarray:
    """For every node, the first node after ``root`` on its shortest path (-1 if none).

    Pointer jumping over the predecessor tree: O(log depth) vectorized passes.
    """
    parent = pred.astype(np.intp)
    at_top = (parent == root) | (parent < 0)
    parent[at_top] = np.flatnonzero(at_top)
    for _ in range(64):
        nxt = parent[parent]
        if np.array_equal(nxt, parent):
            break
        parent = nxt
    out = np.where(pred < 0, -1, parent)
    out[root] = -1
    return out


class ExtendedGraphBuilder(GraphBuilder):
    """The ``trailblaze`` observation: the paper's graph plus path distances and memory."""

    observation = "trailblaze"

    def __init__(self, max_frontiers: int = 256, k: int = 3) -> None:
        super().__init__(max_frontiers, k)
        self.n_features = N_FEATURES
        self.edge_dim = 2

    def graph(self, ctx: MapContext, visits: np.ndarray | None = None) -> ExplorationGraph:
        """The graph without padding (``build`` pads it into the observation dict)."""
        state = ctx.state
        rows, cols = state.shape
        if visits is None:
            visits = np.zeros(state.shape, dtype=np.int32)
        wp = np.asarray(ctx.cell)[None, :] + ACTIONS
        graph = free_graph(state)
        agent = ctx.cell[0] * cols + ctx.cell[1]
        d_agent_all, pred = dijkstra(
            graph, directed=True, indices=agent, unweighted=True, return_predecessors=True
        )
        fc = ctx.frontier_cells
        flat = fc[:, 0] * cols + fc[:, 1]
        d_agent = d_agent_all[flat]
        # Frontier cap: nearest by path (unreachable ones last, by Euclidean distance).
        keep = np.arange(len(fc))
        if len(fc) > self.max_frontiers:
            eu = np.hypot(fc[:, 0] - ctx.cell[0], fc[:, 1] - ctx.cell[1])
            key = np.where(np.isfinite(d_agent), d_agent, 1e6 + eu)
            keep = np.sort(np.argsort(key, kind="stable")[: self.max_frontiers])
            fc, flat, d_agent = fc[keep], flat[keep], d_agent[keep]
        self.last_keep, self.last_free = keep, graph  # for ``graph.utility``
        nf = len(fc)
        visited_all = visits[ctx.frontier_cells[:, 0], ctx.frontier_cells[:, 1]] > 0
        visited_f = visited_all[keep]
        # Waypoint -> nearest target frontier (unvisited first, as FrontierExplorer).
        d_min = np.full(N_ACTIONS, np.inf)
        if len(ctx.frontier_cells):
            fresh = ~visited_all
            targets = ctx.frontier_cells[fresh] if fresh.any() else ctx.frontier_cells
            d_tgt = dijkstra(graph, directed=True, indices=targets[:, 0] * cols + targets[:, 1],
                             unweighted=True, min_only=True)
            inside = (wp[:, 0] >= 0) & (wp[:, 0] < rows) & (wp[:, 1] >= 0) & (wp[:, 1] < cols)
            d_min[inside] = d_tgt[wp[inside, 0] * cols + wp[inside, 1]]
            blocked = ~ctx.feasible
            blocked[NULL_ACTION] = False
            d_min[blocked] = np.inf  # moves the filter would not keep lead nowhere

        x = np.zeros((N_ACTIONS + nf, self.n_features), dtype=np.float32)
        x[:, :8] = self.node_features(ctx, keep)[:, :8]
        cells = np.concatenate([wp, fc], axis=0)
        e = 8  # first extra column
        x[:N_ACTIONS, e] = _scale(d_min)
        both = np.isfinite(d_min) & np.isfinite(d_min[NULL_ACTION])
        delta = np.clip(np.where(both, d_min - np.where(both, d_min[NULL_ACTION], 0), 1.0), -1, 1)
        x[:N_ACTIONS, e + 1] = 0.5 * (delta + 1.0)
        if nf:
            x[N_ACTIONS : N_ACTIONS + nf, e] = _scale(d_agent)
            # Attach each frontier to the first waypoint of its shortest path from the agent.
            first = first_moves(pred, agent)[flat]
            reach = np.isfinite(d_agent)
            fi, fj = np.divmod(np.where(first >= 0, first, agent), cols)
            att_path = 3 * (fi - ctx.cell[0] + 1) + (fj - ctx.cell[1] + 1)
            att_path = np.where(d_agent == 0, NULL_ACTION, att_path)
            eu_target, _ = self.frontier_edges(ctx, fc)
            att = np.where(reach, att_path, eu_target).astype(np.int64)
            path = np.where(reach, d_agent, 0.0)
            eu = np.hypot(*(fc - wp[att]).T)
            gain = ctx.frontier_counts[keep, 1] / (2 * self.k + 1) ** 2
            score = np.where(reach & ~visited_f, gain / (path + 1.0), 0.0)
            best = np.zeros(N_ACTIONS)
            np.maximum.at(best, att, score)
            x[:N_ACTIONS, e + 2] = np.clip(best * 4.0, 0.0, 1.0)
            x[:N_ACTIONS, e + 3] = np.bincount(att, minlength=N_ACTIONS) / self.max_frontiers
            x[N_ACTIONS : N_ACTIONS + nf, e + 6] = visited_f
        # Memory around every node.
        n = N_ACTIONS + nf
        inside = (cells[:, 0] >= 0) & (cells[:, 0] < rows) & (cells[:, 1] >= 0) & (
            cells[:, 1] < cols)
        v = np.zeros(n)
        v[inside] = visits[cells[inside, 0], cells[inside, 1]]
        x[:n, e + 4] = np.clip(np.log1p(v) / np.log(64.0), 0.0, 1.0)
        x[:n, e + 5] = _window_share(visits > 0, cells, self.k)

        ne = N_WAYPOINT_EDGES
        edge_index, edge_attr = edge_arrays(nf, np.repeat((_WP_DIST / EDGE_SCALE)[:, None], 2, 1))
        if nf:
            edge_index[1, ne:] = att
            edge_attr[ne:, 0] = eu / EDGE_SCALE
            edge_attr[ne:, 1] = np.where(reach, path / EDGE_SCALE, UNREACHABLE)
        return ExplorationGraph(x, edge_index, edge_attr, ctx.feasible)


def _scale(d: np.ndarray) -> np.ndarray:
    """Path distance to [0, 1]; unreachable is 1."""
    return np.where(np.isfinite(d), np.clip(d / DIST_SCALE, 0.0, 1.0), 1.0)


def _window_share(mask: np.ndarray, cells: np.ndarray, k: int) -> np.ndarray:
    """Share of True cells of ``mask`` in the (2k+1)^2 window around each cell (outside the
    grid counts as False; cells may lie one cell outside, as waypoints do): one gather of
    the window offsets around the given cells."""
    rows, cols = mask.shape
    w, p = 2 * k + 1, k + 1
    stride = cols + 2 * p
    padded = np.zeros((rows + 2 * p, stride), dtype=np.int8)
    padded[p : p + rows, p : p + cols] = mask
    key = (stride, k)
    off = _WINDOW_OFFSETS.get(key)
    if off is None:
        di, dj = np.divmod(np.arange(w * w), w)
        off = _WINDOW_OFFSETS[key] = (di * stride + dj).astype(np.intp)
    # The window of cell (i, j) starts at padded (i + 1, j + 1).
    start = (np.asarray(cells[:, 0], dtype=np.intp) + 1) * stride + cells[:, 1] + 1
    s = padded.reshape(-1)[start[:, None] + off[None, :]].sum(axis=1, dtype=np.int32)
    return s / w**2


_WINDOW_OFFSETS: dict[tuple[int, int], np.ndarray] = {}
