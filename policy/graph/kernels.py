"""Numba kernel of the paper's padded exploration graph (``GraphBuilder.build``, same bits).

The numpy path in ``policy.graph.paper`` stays the reference (``policy.mapping.kernels.ENABLED``
False); ``tests/policy/mapping/test_kernels.py`` compares both on real episodes.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def paper_padded(feasible, sums, ci, cj, cells, counts, keep, capped, wp_src, wp_dst, wp_dist,
                 max_nodes, max_edges, win, u_shift, f_shift):  # pragma: no cover - jitted
    """(x, node_mask, edge_index, edge_attr, edge_mask, action_mask) of the paper's graph."""
    n_act = feasible.shape[0]
    n_wp = wp_src.shape[0]
    nf = keep.shape[0] if capped else cells.shape[0]
    n, m = n_act + nf, n_wp + nf
    inv = 1.0 / win
    x = np.zeros((max_nodes, 8), np.float32)
    action_mask = np.zeros(n_act, np.float32)
    for a in range(n_act):
        x[a, 0 if a == n_act // 2 else (1 if feasible[a] else 2)] = 1.0
        action_mask[a] = 1.0 if feasible[a] else 0.0
        s = sums[ci + a // 3, cj + a % 3]
        fr = s & 63
        un = (s >> u_shift) & 63
        x[a, 4] = fr * inv
        x[a, 5] = un * inv
        x[a, 6] = (win - fr - un) * inv
        x[a, 7] = (s >> f_shift) * inv
    node_mask = np.zeros(max_nodes, np.float32)
    node_mask[:n] = 1.0
    edge_index = np.zeros((2, max_edges), np.int64)
    edge_attr = np.zeros((max_edges, 1), np.float32)
    for e in range(n_wp):
        edge_index[0, e] = wp_src[e]
        edge_index[1, e] = wp_dst[e]
        edge_attr[e, 0] = wp_dist[e]
    for t in range(nf):
        f = keep[t] if capped else t
        node = n_act + t
        x[node, 3] = 1.0
        for c in range(4):
            x[node, 4 + c] = counts[f, c] * inv
        di = cells[f, 0] - ci
        dj = cells[f, 1] - cj
        ti = min(max(di, -1), 1)
        tj = min(max(dj, -1), 1)
        edge_index[0, n_wp + t] = node
        edge_index[1, n_wp + t] = 3 * (ti + 1) + (tj + 1)
        edge_attr[n_wp + t, 0] = np.hypot(np.float64(di - ti), np.float64(dj - tj))
    edge_mask = np.zeros(max_edges, np.float32)
    edge_mask[:m] = 1.0
    return x, node_mask, edge_index, edge_attr, edge_mask, action_mask
