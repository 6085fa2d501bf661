"""The ``trailblaze-v2`` observation: ``trailblaze``'s graph plus information gain and clusters."""

from __future__ import annotations

import numpy as np
from scipy.ndimage import label
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from trailblaze.policy.graph.extended import DIST_SCALE, ExtendedGraphBuilder
from trailblaze.policy.graph.extended import N_FEATURES as V1_FEATURES
from trailblaze.policy.graph.paper import N_WAYPOINT_EDGES, ExplorationGraph, MapContext
from trailblaze.policy.mapping.actions import ACTIONS, N_ACTIONS, NULL_ACTION
from trailblaze.policy.mapping.gain import unknown_within
from trailblaze.policy.mapping.grid import UNKNOWN

UTILITY_LAMBDA = 0.15
"""lambda of the utility cost d - lambda x gain (``explorers.utility.DEFAULT_LAMBDA``)."""
GAIN_RADIUS = 5.0
"""Gain disc radius in cells (the grid world's LiDAR range, 5 m at 1 m cells)."""
V2_FEATURES = ("utility_to_go", "utility_delta", "best_disc_gain", "disc_gain",
               "cluster_size")
"""Columns after ``trailblaze``'s 15: waypoints get the first three, frontiers the last two."""
N_FEATURES = V1_FEATURES + len(V2_FEATURES)
_DISC_CELLS = float(np.pi * GAIN_RADIUS**2)
_CLUSTER_SCALE = 64.0
_EIGHT = np.ones((3, 3), dtype=bool)


def utility_field(graph: csr_matrix, targets: np.ndarray, gain: np.ndarray,
                  lam: float) -> np.ndarray:
    """For every cell c (flat), min over targets f of d(c, f) - lam * gain(f) (inf: none).

    One Dijkstra from a super-source joined to each target by lam * (max gain - gain(f)) + 1
    (weights stay > 0, scipy drops zero-weight entries); the offset is taken off after.
    """
    n = graph.shape[0]
    w = lam * (gain.max() - gain) + 1.0
    indptr = np.concatenate([graph.indptr, [graph.indptr[-1] + len(targets)]])
    aug = csr_matrix((np.concatenate([graph.data, w]),
                      np.concatenate([graph.indices, targets]), indptr), shape=(n + 1, n + 1))
    d = dijkstra(aug, directed=True, indices=n)[:n]
    return d - (lam * gain.max() + 1.0)


class UtilityGraphBuilder(ExtendedGraphBuilder):
    """``trailblaze`` plus what the utility frontier planner decides on.

    * ``utility_to_go`` (waypoints): U(w) = min over target frontiers f of path(w, f) - lambda
      x g(f), g = unknown cells within the LiDAR range of f (``explorers.utility``'s cost;
      targets: unvisited frontiers, else all), as (U + 16) / 80 clipped to [0, 1].
    * ``utility_delta``: U(w) - U(agent) clipped to [-1, 1] -> [0, 1]; -1 (0.0) marks a first
      move of the utility planner's path. Infeasible moves get 1 for both.
    * ``best_disc_gain`` (waypoints): max g(f) / (pi r^2) over the frontiers attached to it.
    * ``disc_gain`` (frontiers): g(f) / (pi r^2); ``cluster_size``: cells of its 8-connected
      frontier cluster / 64, clipped.
    """

    observation = "trailblaze-v2"

    def __init__(self, max_frontiers: int = 256, k: int = 3) -> None:
        super().__init__(max_frontiers, k)
        self.n_features = N_FEATURES

    def graph(self, ctx: MapContext, visits: np.ndarray | None = None) -> ExplorationGraph:
        g = super().graph(ctx, visits)
        keep, free = self.last_keep, self.last_free
        if visits is None:
            visits = np.zeros(ctx.state.shape, dtype=np.int32)
        rows, cols = ctx.state.shape
        e = V1_FEATURES
        x = g.x
        util = np.full(N_ACTIONS, np.inf)
        fc_all = ctx.frontier_cells
        if len(fc_all):
            gain_map = ctx.cache.get("disc_gain")
            if gain_map is None:
                gain_map = ctx.cache["disc_gain"] = unknown_within(
                    ctx.state == UNKNOWN, GAIN_RADIUS).astype(float)
            gain_all = gain_map[fc_all[:, 0], fc_all[:, 1]]
            fresh = visits[fc_all[:, 0], fc_all[:, 1]] == 0
            sel = fresh if fresh.any() else np.ones(len(fc_all), dtype=bool)
            flat = fc_all[sel, 0] * cols + fc_all[sel, 1]
            field = utility_field(free, flat, gain_all[sel], UTILITY_LAMBDA)
            wp = np.asarray(ctx.cell)[None, :] + ACTIONS
            inside = (wp[:, 0] >= 0) & (wp[:, 0] < rows) & (wp[:, 1] >= 0) & (wp[:, 1] < cols)
            util[inside] = field[wp[inside, 0] * cols + wp[inside, 1]]
            blocked = ~ctx.feasible
            blocked[NULL_ACTION] = False
            util[blocked] = np.inf
            labels = ctx.cache.get("frontier_labels")
            if labels is None:
                labels = ctx.cache["frontier_labels"] = label(ctx.frontier, _EIGHT)[0]
            lab = labels[fc_all[keep, 0], fc_all[keep, 1]]
            sizes = np.bincount(labels.ravel())
            nf = len(keep)
            gk = gain_all[keep] / _DISC_CELLS
            x[N_ACTIONS : N_ACTIONS + nf, e + 3] = np.clip(gk, 0.0, 1.0)
            x[N_ACTIONS : N_ACTIONS + nf, e + 4] = np.clip(sizes[lab] / _CLUSTER_SCALE, 0, 1)
            att = g.edge_index[1, N_WAYPOINT_EDGES:]
            best = np.zeros(N_ACTIONS)
            np.maximum.at(best, att, gk)
            x[:N_ACTIONS, e + 2] = np.clip(best, 0.0, 1.0)
        fin = np.isfinite(util)
        x[:N_ACTIONS, e] = np.where(fin, np.clip((util + 16.0) / (DIST_SCALE + 16.0), 0, 1), 1)
        both = fin & np.isfinite(util[NULL_ACTION])
        delta = np.clip(np.where(both, util - np.where(both, util[NULL_ACTION], 0), 1.0), -1, 1)
        x[:N_ACTIONS, e + 1] = 0.5 * (delta + 1.0)
        return g
