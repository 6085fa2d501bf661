"""Fast CPU inference of a trained policy network in numpy (decisions, not training).

One exploration decision is a forward pass over a graph of 10 to 265 nodes; in eager torch
most of its time is per-operator overhead. ``NumpyPolicy`` holds the policy network's
parameters as numpy arrays and runs the same computation as ``PolicyNet.forward`` (the
``gatv2`` formula of ``policy.model.networks``, float32) on a ``CompactGraph`` built straight
from the padded observations. ``tests/policy/model/test_infer.py`` checks logits and attention
against the torch network.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trailblaze.policy.graph.paper import ExplorationGraph
from trailblaze.policy.mapping.actions import N_ACTIONS, NULL_ACTION
from trailblaze.policy.model.networks import PolicyNet


@dataclass
class CompactGraph:
    """The valid nodes and edges of B padded observations, self-loops added (as
    ``trailblaze.policy.model.networks.to_batch`` lays them out), plus what attention needs."""

    x: np.ndarray
    """(n, F) float32 node features."""
    edge_index: np.ndarray
    """(2, E) int64: the kept edges in observation order, then one self-loop per node."""
    waypoints: np.ndarray
    """(B, 9) node index of each action's waypoint."""
    action_mask: np.ndarray
    """(B, 9) bool feasible moves."""
    order: np.ndarray
    """Indices of the edges into nodes with more than one incoming edge, sorted by target."""
    starts: np.ndarray
    """Start of each target's run within ``order``."""
    targets: np.ndarray
    """The target node of each run."""
    attr: np.ndarray
    """(len(order), edge_dim) attributes of those edges."""
    order_src: np.ndarray
    """Source node of each edge of ``order``."""
    solo_src: np.ndarray
    """Source and target node of each edge of ``solo``."""
    solo_dst: np.ndarray
    seg: np.ndarray
    """Run index of each edge of ``order``."""

    @classmethod
    def from_observations(cls, obs: list[dict[str, np.ndarray]]) -> CompactGraph:
        """From padded observations (any node order after the 9 waypoints, any padding)."""
        graphs = []
        for o in obs:
            keep = o["node_mask"] > 0.5
            new_id = np.cumsum(keep) - 1
            ei = np.clip(o["edge_index"].astype(np.int64), 0, keep.shape[0] - 1)
            ok = (o["edge_mask"] > 0.5) & keep[ei[0]] & keep[ei[1]]
            graphs.append(ExplorationGraph(o["x"][keep], new_id[ei[:, ok]], o["edge_attr"][ok],
                                           o["action_mask"] > 0.5))
        return cls.from_graphs(graphs)

    @classmethod
    def from_graphs(cls, graphs: list[ExplorationGraph]) -> CompactGraph:
        """From unpadded graphs (``GraphBuilder.graph``): node k < 9 is action k's waypoint."""
        if len(graphs) == 1:
            g = graphs[0]
            x, ei, ea = g.x, g.edge_index, g.edge_attr
            wps = np.arange(N_ACTIONS)[None, :]
            feasible = np.asarray(g.feasible, dtype=bool)[None, :]
        else:
            sizes = np.array([g.x.shape[0] for g in graphs])
            offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]])
            x = np.concatenate([g.x for g in graphs])
            ei = np.concatenate([g.edge_index + o for g, o in zip(graphs, offsets, strict=True)],
                                axis=1)
            ea = np.concatenate([g.edge_attr for g in graphs])
            wps = offsets[:, None] + np.arange(N_ACTIONS)[None, :]
            feasible = np.stack([np.asarray(g.feasible, dtype=bool) for g in graphs])
        x = x.astype(np.float32, copy=False)
        ea = ea.astype(np.float32, copy=False)
        ei = ei.astype(np.int64, copy=False)
        n = x.shape[0]
        # Self-loops with the mean attribute of the node's incoming edges (0 without any).
        deg = np.bincount(ei[1], minlength=n)
        inv = 1.0 / np.maximum(deg, 1)
        loop_attr = np.stack(
            [np.bincount(ei[1], weights=ea[:, k], minlength=n) * inv for k in range(ea.shape[1])],
            axis=1,
        ).astype(np.float32)
        loops = np.arange(n)
        edge_index = np.concatenate([ei, np.stack([loops, loops])], axis=1)
        edge_attr = np.concatenate([ea, loop_attr])
        dst = edge_index[1]
        many = (deg + 1)[dst] > 1
        multi = np.flatnonzero(many)
        order = multi[np.argsort(dst[multi], kind="stable")]
        sorted_dst = dst[order]
        first = np.ones(len(order), dtype=bool)  # edge starts a new target's run
        first[1:] = sorted_dst[1:] != sorted_dst[:-1]
        starts = np.flatnonzero(first)
        solo = np.flatnonzero(~many)
        return cls(x=x, edge_index=edge_index, waypoints=wps, action_mask=feasible, order=order,
                   starts=starts, targets=sorted_dst[starts], attr=edge_attr[order],
                   order_src=edge_index[0, order], solo_src=edge_index[0, solo],
                   solo_dst=dst[solo], seg=np.cumsum(first) - 1)


class _Layer:
    """One GATv2Conv's parameters as float32 arrays."""

    def __init__(self, conv) -> None:
        def arr(t) -> np.ndarray:
            return t.detach().cpu().numpy().astype(np.float32)

        self.heads, self.ch = conv.heads, conv.out_channels
        zero = np.zeros(self.heads * self.ch, dtype=np.float32)
        bl = arr(conv.lin_l.bias) if conv.lin_l.bias is not None else zero
        br = arr(conv.lin_r.bias) if conv.lin_r.bias is not None else zero
        self.wl, self.bl = arr(conv.lin_l.weight).T.copy(), bl
        self.wr, self.br = arr(conv.lin_r.weight).T.copy(), br
        self.we = arr(conv.lin_edge.weight).T.copy()
        self.att = arr(conv.att).reshape(self.heads, self.ch)
        self.bias = arr(conv.bias) if conv.bias is not None else 0.0
        self.slope = np.float32(conv.negative_slope)
        self.concat = bool(conv.concat)

    def __call__(self, x: np.ndarray, g: CompactGraph,
                 attention: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        n, h, c = x.shape[0], self.heads, self.ch
        x_l = (x @ self.wl + self.bl).reshape(n, h, c)
        out = np.empty((n, h, c), dtype=np.float32)
        out[g.solo_dst] = x_l[g.solo_src]
        alpha_all = np.ones((g.edge_index.shape[1], h), dtype=np.float32) if attention else None
        if len(g.order):
            # x_r only at the targets of attention (9 per graph), expanded per edge by ``seg``.
            x_r = (x[g.targets] @ self.wr + self.br).reshape(-1, h, c)
            x_j = x_l[g.order_src]
            z = x_j + x_r[g.seg] + (g.attr @ self.we).reshape(-1, h, c)
            z = np.maximum(z, z * self.slope)
            score = (z * self.att).sum(axis=-1)
            top = np.maximum.reduceat(score, g.starts, axis=0)
            w = np.exp(score - top[g.seg])
            den = np.add.reduceat(w, g.starts, axis=0) + np.float32(1e-16)
            alpha = w / den[g.seg]
            out[g.targets] = np.add.reduceat(x_j * alpha[:, :, None], g.starts, axis=0)
            if attention:
                alpha_all[g.order] = alpha
        out = out.reshape(n, h * c) if self.concat else out.mean(axis=1)
        return out + self.bias, alpha_all


class NumpyPolicy:
    """``PolicyNet`` in numpy: ``logits(graph)`` -> ((B, 9) logits, attention per layer)."""

    def __init__(self, policy: PolicyNet) -> None:
        gnn = policy.gnn
        self.mask_infeasible = policy.cfg.mask_infeasible
        self.conv1 = _Layer(gnn.conv1)
        self.conv_mid = _Layer(gnn.conv_mid) if gnn.conv_mid is not None else None
        self.conv2 = _Layer(gnn.conv2)
        self.head = None
        if gnn.head is not None:
            lin1, lin2 = gnn.head[0], gnn.head[2]
            self.head = tuple(
                t.detach().cpu().numpy().astype(np.float32)
                for t in (lin1.weight.T, lin1.bias, lin2.weight.T, lin2.bias)
            )

    def logits(self, g: CompactGraph, attention: bool = True
               ) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
        """(B, 9) logits and, with ``attention``, (edge_index, alpha) per layer (else [])."""
        att = []

        def conv(layer: _Layer, h: np.ndarray) -> np.ndarray:
            out, alpha = layer(h, g, attention)
            if attention:
                att.append((g.edge_index, alpha))
            return out

        h = np.maximum(conv(self.conv1, g.x), 0.0)
        if self.conv_mid is not None:
            h = h + np.maximum(conv(self.conv_mid, h), 0.0)
        h = conv(self.conv2, h)
        h = h[g.waypoints]  # (B, 9, C)
        if self.head is not None:
            w1, b1, w2, b2 = self.head
            z = np.concatenate([np.maximum(h, 0.0), g.x[g.waypoints]], axis=-1)
            h = np.maximum(z @ w1 + b1, 0.0) @ w2 + b2
        logits = h[..., 0].astype(np.float64)
        if self.mask_infeasible:
            logits = np.where(move_mask(g.action_mask), logits, -np.inf)
        return logits, att


def move_mask(feasible: np.ndarray) -> np.ndarray:
    """numpy twin of ``trailblaze.policy.model.networks.move_mask``."""
    other = feasible.copy()
    other[:, NULL_ACTION] = False
    any_other = other.any(axis=1, keepdims=True)
    keep = feasible & any_other
    keep[:, NULL_ACTION] = ~any_other[:, 0]
    return keep


def softmax(logits: np.ndarray) -> np.ndarray:
    """Row-wise softmax in float64 (rows of -inf but one are fine)."""
    z = logits - logits.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)
