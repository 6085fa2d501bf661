"""The exploration graph o_t (paper, "Agent's observation space"), padded for SB3 or as PyG.

Nodes: the 9 next-step waypoints (node k is action k, ``policy.actions``; node 4 is the
agent's cell) followed by the frontier cells. Node features x_i = [one-hot class (agent,
traversable waypoint, non-traversable waypoint, frontier), Gamma counts of free, unknown,
occupied, frontier cells in the (2k+1)^2 window / (2k+1)^2].

Edges: both directions between every pair of waypoints (72), and one edge from each frontier
to its nearest waypoint (Eq. closest_nav; ties go to the lowest waypoint index). Edge
attribute: Euclidean distance between the cell centres in cell units.

Readings of the paper fixed here:
* "traversable waypoint" means feasible under the safety filter (known free, inside the map,
  corner rule for diagonals): the class tells the policy which moves the filter will keep.
* A frontier that is also one of the 9 waypoints is still a frontier node (joined to its own
  waypoint by a zero-length edge), so a frontier next to the agent stays visible as one.
* Frontier cap: the padded form holds at most ``max_frontiers`` frontier nodes; when there
  are more, the nearest to the agent are kept (ties by row-major cell order). How often the
  nominal world hits the cap is measured by ``trailblaze bench`` (docs/BENCHMARKS.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from policy.actions import ACTIONS, N_ACTIONS, NULL_ACTION
from policy.frontiers import WindowCounts, frontier_mask, potential
from policy.safety_filter import feasible_actions

N_CLASSES = 4
AGENT, TRAVERSABLE, BLOCKED, FRONTIER = range(N_CLASSES)
PAPER_FEATURES = 8

_WP_SRC, _WP_DST = np.nonzero(~np.eye(N_ACTIONS, dtype=bool))
_WP_DIST = np.linalg.norm(ACTIONS[_WP_SRC] - ACTIONS[_WP_DST], axis=1)
N_WAYPOINT_EDGES = len(_WP_SRC)


@dataclass
class MapContext:
    """Derived quantities of one (map, agent cell) pair, shared by graph, reward and filter."""

    state: np.ndarray
    cell: tuple[int, int]
    frontier: np.ndarray
    """Bool (rows, cols) frontier mask."""
    frontier_cells: np.ndarray
    """(F, 2) int frontier cells, row-major order."""
    feasible: np.ndarray
    """Bool (9,) feasible moves."""
    counts: WindowCounts

    @classmethod
    def build(cls, state: np.ndarray, cell: tuple[int, int], k: int = 3) -> MapContext:
        fr = frontier_mask(state)
        return cls(
            state=state,
            cell=(int(cell[0]), int(cell[1])),
            frontier=fr,
            frontier_cells=np.argwhere(fr),
            feasible=feasible_actions(state, cell),
            counts=WindowCounts(state, fr, k),
        )

    def potential(self) -> float:
        """Phi_t of Eq. (potential_field) for this map and agent cell."""
        fc = self.frontier_cells
        unk = self.counts.counts(fc)[:, 1] if len(fc) else np.zeros(0)
        return potential(fc, unk, self.cell)


class GraphBuilder:
    """Builds the paper's exploration graph as a fixed-shape dict of arrays with masks."""

    observation = "paper"

    def __init__(self, max_frontiers: int = 256, k: int = 3) -> None:
        if max_frontiers < 1:
            raise ValueError(f"max_frontiers must be >= 1, got {max_frontiers}")
        self.max_frontiers = int(max_frontiers)
        self.k = int(k)
        self.n_features = PAPER_FEATURES
        self.max_nodes = N_ACTIONS + self.max_frontiers
        self.max_edges = N_WAYPOINT_EDGES + self.max_frontiers
        self.edge_dim = 1

    def select_frontiers(self, ctx: MapContext) -> tuple[np.ndarray, bool]:
        """Frontier cells kept as nodes (nearest first when capped) and whether capped."""
        fc = ctx.frontier_cells
        if len(fc) <= self.max_frontiers:
            return fc, False
        d2 = (fc[:, 0] - ctx.cell[0]) ** 2 + (fc[:, 1] - ctx.cell[1]) ** 2
        keep = np.sort(np.argsort(d2, kind="stable")[: self.max_frontiers])
        return fc[keep], True

    def node_features(self, ctx: MapContext, frontiers: np.ndarray) -> np.ndarray:
        """(9 + F, 8) float32 features of the waypoint nodes then the frontier nodes."""
        wp = np.asarray(ctx.cell)[None, :] + ACTIONS
        cells = np.concatenate([wp, frontiers], axis=0)
        n = len(cells)
        x = np.zeros((n, self.n_features), dtype=np.float32)
        cls = np.where(ctx.feasible, TRAVERSABLE, BLOCKED)
        cls[NULL_ACTION] = AGENT
        x[np.arange(N_ACTIONS), cls] = 1.0
        x[N_ACTIONS:, FRONTIER] = 1.0
        win = (2 * self.k + 1) ** 2
        x[:, 4:8] = ctx.counts.counts(cells) / win
        return x

    def frontier_edges(
        self, ctx: MapContext, frontiers: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(target waypoint per frontier, distance) for the frontier -> waypoint edges."""
        wp = np.asarray(ctx.cell)[None, :] + ACTIONS
        diff = frontiers[:, None, :] - wp[None, :, :]
        d = np.hypot(diff[..., 0], diff[..., 1])
        target = np.argmin(d, axis=1)
        return target, d[np.arange(len(frontiers)), target]

    def build(self, ctx: MapContext, visits: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """The padded observation dict (see ``observation_space`` in ``policy.env``)."""
        frontiers, _ = self.select_frontiers(ctx)
        nf = len(frontiers)
        x = np.zeros((self.max_nodes, self.n_features), dtype=np.float32)
        x[: N_ACTIONS + nf] = self.node_features(ctx, frontiers)
        node_mask = np.zeros(self.max_nodes, dtype=np.float32)
        node_mask[: N_ACTIONS + nf] = 1.0
        edge_index = np.zeros((2, self.max_edges), dtype=np.int64)
        edge_attr = np.zeros((self.max_edges, 1), dtype=np.float32)
        edge_mask = np.zeros(self.max_edges, dtype=np.float32)
        ne = N_WAYPOINT_EDGES
        edge_index[0, :ne] = _WP_SRC
        edge_index[1, :ne] = _WP_DST
        edge_attr[:ne, 0] = _WP_DIST
        if nf:
            target, dist = self.frontier_edges(ctx, frontiers)
            edge_index[0, ne : ne + nf] = N_ACTIONS + np.arange(nf)
            edge_index[1, ne : ne + nf] = target
            edge_attr[ne : ne + nf, 0] = dist
        edge_mask[: ne + nf] = 1.0
        return {
            "x": x,
            "node_mask": node_mask,
            "edge_index": edge_index,
            "edge_attr": edge_attr,
            "edge_mask": edge_mask,
            "action_mask": ctx.feasible.astype(np.float32),
        }


def to_pyg(obs: dict[str, np.ndarray]):
    """A ``torch_geometric.data.Data`` from one padded observation (padding removed)."""
    import torch
    from torch_geometric.data import Data

    n = int(np.count_nonzero(obs["node_mask"]))
    e = np.asarray(obs["edge_mask"]) > 0
    return Data(
        x=torch.as_tensor(np.asarray(obs["x"])[:n], dtype=torch.float32),
        edge_index=torch.as_tensor(np.asarray(obs["edge_index"])[:, e], dtype=torch.long),
        edge_attr=torch.as_tensor(np.asarray(obs["edge_attr"])[e], dtype=torch.float32),
    )
