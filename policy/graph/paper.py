"""The exploration graph o_t (paper, "Agent's observation space"), padded for SB3 or as PyG.

Nodes: the 9 next-step waypoints (node k is action k, ``policy.mapping.actions``; node 4 is the
agent's cell) followed by the frontier cells. Node features x_i = [one-hot class (agent,
traversable waypoint, non-traversable waypoint, frontier), Gamma counts of free, unknown,
occupied, frontier cells in the (2k+1)^2 window / (2k+1)^2].

Edges: both directions between every pair of waypoints (72), and one edge from each frontier
to its nearest waypoint (Eq. closest_nav; the nearest is unique on a grid). Edge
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

from dataclasses import dataclass, field

import numpy as np

from trailblaze.policy.graph import kernels as graph_kernels
from trailblaze.policy.mapping import kernels
from trailblaze.policy.mapping.actions import ACTIONS, N_ACTIONS, NULL_ACTION
from trailblaze.policy.mapping.frontiers import WindowCounts, potential
from trailblaze.policy.mapping.safety_filter import feasible_actions

N_CLASSES = 4
AGENT, TRAVERSABLE, BLOCKED, FRONTIER = range(N_CLASSES)
PAPER_FEATURES = 8

_WP_SRC, _WP_DST = np.nonzero(~np.eye(N_ACTIONS, dtype=bool))
_WP_DIST = np.linalg.norm(ACTIONS[_WP_SRC] - ACTIONS[_WP_DST], axis=1)
N_WAYPOINT_EDGES = len(_WP_SRC)
_NO_KEEP = np.zeros(0, dtype=np.int64)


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

    counts_version: int = -1
    """``counts.version`` when this context was built: per-map caches are valid while equal."""
    cache: dict = field(default_factory=dict)
    """Per-map derived arrays (frontier counts, builders' frontier features), shared with
    later contexts of the same map version."""

    @classmethod
    def build(
        cls,
        state: np.ndarray,
        cell: tuple[int, int],
        k: int = 3,
        counts: WindowCounts | None = None,
        reuse: MapContext | None = None,
        move_ok: np.ndarray | None = None,
    ) -> MapContext:
        """Context of ``state`` seen from ``cell``.

        Pass ``counts`` kept up to date by the caller to avoid recomputing it, and ``reuse``,
        the previous context, to share its per-map caches while the map has not changed.
        A context is valid until the map changes. ``move_ok`` (bool (9,)), when given, further
        restricts the feasible moves (``policy.mapping.clearance``: paths a real body can walk).
        """
        counts = WindowCounts(state, k) if counts is None else counts
        if reuse is not None and reuse.counts is counts and reuse.counts_version == counts.version:
            frontier_cells, cache = reuse.frontier_cells, reuse.cache
        elif kernels.ENABLED:
            frontier_cells, fcounts = kernels.frontier_stats(
                counts.frontier, counts._sums, counts.win, 6, 12)
            cache = {"frontier_counts": fcounts}
        else:
            flat = np.flatnonzero(counts.frontier)
            frontier_cells = np.empty((len(flat), 2), dtype=np.int64)
            np.divmod(flat, state.shape[1], out=(frontier_cells[:, 0], frontier_cells[:, 1]))
            cache = {}
        return cls(
            state=state,
            cell=(int(cell[0]), int(cell[1])),
            frontier=counts.frontier,
            frontier_cells=frontier_cells,
            feasible=feasible_actions(state, cell) if move_ok is None
            else feasible_actions(state, cell) & move_ok,
            counts=counts,
            counts_version=counts.version,
            cache=cache,
        )

    @property
    def frontier_counts(self) -> np.ndarray:
        """(F, 4) window counts of every frontier cell (computed once)."""
        fc = self.cache.get("frontier_counts")
        if fc is None:
            fc = self.cache["frontier_counts"] = self.counts.counts(self.frontier_cells)
        return fc

    def potential(self) -> float:
        """Phi_t of Eq. (potential_field) for this map and agent cell."""
        if kernels.ENABLED:
            return kernels.potential(self.frontier_cells, self.frontier_counts, *self.cell)
        return potential(self.frontier_cells, self.frontier_counts[:, 1], self.cell)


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

    def select_frontiers(self, ctx: MapContext) -> np.ndarray:
        """Indices into ``ctx.frontier_cells`` of the frontier nodes (nearest kept if capped)."""
        fc = ctx.frontier_cells
        if len(fc) <= self.max_frontiers:
            return np.arange(len(fc))
        d2 = (fc[:, 0] - ctx.cell[0]) ** 2 + (fc[:, 1] - ctx.cell[1]) ** 2
        return np.sort(np.argsort(d2, kind="stable")[: self.max_frontiers])

    def node_features(self, ctx: MapContext, keep: np.ndarray) -> np.ndarray:
        """(9 + F, 8) float32 features of the waypoint nodes then the kept frontier nodes."""
        n = N_ACTIONS + len(keep)
        x = np.zeros((n, self.n_features), dtype=np.float32)
        cls = np.where(ctx.feasible, TRAVERSABLE, BLOCKED)
        cls[NULL_ACTION] = AGENT
        x[np.arange(N_ACTIONS), cls] = 1.0
        inv = 1.0 / (2 * self.k + 1) ** 2
        x[:N_ACTIONS, 4:8] = ctx.counts.counts_around(ctx.cell) * inv
        fx = ctx.cache.get("paper_frontier_x")
        if fx is None:
            fx = np.zeros((len(ctx.frontier_cells), PAPER_FEATURES), dtype=np.float32)
            fx[:, FRONTIER] = 1.0
            fx[:, 4:8] = ctx.frontier_counts * inv
            ctx.cache["paper_frontier_x"] = fx
        x[N_ACTIONS:, :PAPER_FEATURES] = fx[keep]
        return x

    def frontier_edges(
        self, ctx: MapContext, frontiers: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(target waypoint per frontier, distance) for the frontier -> waypoint edges."""
        # The waypoints form a 3 x 3 block, so the nearest one to an integer cell is the
        # per-axis clamp of its offset (unique: integer offsets never tie).
        di = frontiers[:, 0] - ctx.cell[0]
        dj = frontiers[:, 1] - ctx.cell[1]
        ci = np.minimum(np.maximum(di, -1), 1)
        cj = np.minimum(np.maximum(dj, -1), 1)
        target = 3 * (ci + 1) + (cj + 1)
        return target, np.hypot(di - ci, dj - cj)

    def graph(self, ctx: MapContext, visits: np.ndarray | None = None) -> ExplorationGraph:
        """The graph without padding: waypoint nodes 0..8, then the kept frontier nodes."""
        keep = self.select_frontiers(ctx)
        frontiers = ctx.frontier_cells[keep]
        nf = len(frontiers)
        x = self.node_features(ctx, keep)
        edge_index, edge_attr = edge_arrays(nf, _WP_DIST[:, None])
        if nf:
            target, dist = self.frontier_edges(ctx, frontiers)
            edge_index[1, N_WAYPOINT_EDGES:] = target
            edge_attr[N_WAYPOINT_EDGES:, 0] = dist
        return ExplorationGraph(x, edge_index, edge_attr, ctx.feasible)

    def build(self, ctx: MapContext, visits: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """The padded observation dict (see ``observation_space`` in ``policy.gridworld.env``)."""
        if type(self).graph is not GraphBuilder.graph:
            return self.pad(self.graph(ctx, visits))
        # The paper's graph laid out straight into the padded arrays (same values as
        # ``pad(graph(ctx))``, without the unpadded copies).
        if kernels.ENABLED and type(self) is GraphBuilder:  # one compiled pass, same bits
            fc = ctx.frontier_cells
            capped = len(fc) > self.max_frontiers
            keep = self.select_frontiers(ctx) if capped else _NO_KEEP
            x, node_mask, edge_index, edge_attr, edge_mask, action_mask = (
                graph_kernels.paper_padded(
                    ctx.feasible, ctx.counts._sums, ctx.cell[0], ctx.cell[1], fc,
                    ctx.frontier_counts, keep, capped, _WP_SRC, _WP_DST, _WP_DIST,
                    self.max_nodes, self.max_edges, (2 * self.k + 1) ** 2, 6, 12))
            return {"x": x, "node_mask": node_mask, "edge_index": edge_index,
                    "edge_attr": edge_attr, "edge_mask": edge_mask, "action_mask": action_mask}
        keep = self.select_frontiers(ctx)
        nf = len(keep)
        n, m = N_ACTIONS + nf, N_WAYPOINT_EDGES + nf
        x = np.zeros((self.max_nodes, self.n_features), dtype=np.float32)
        x[:n] = self.node_features(ctx, keep)
        node_mask = np.zeros(self.max_nodes, dtype=np.float32)
        node_mask[:n] = 1.0
        edge_index = self._padded_edge_index().copy()
        edge_index[0, m:] = 0
        edge_attr = np.zeros((self.max_edges, 1), dtype=np.float32)
        edge_attr[:N_WAYPOINT_EDGES, 0] = _WP_DIST
        if nf:
            target, dist = self.frontier_edges(ctx, ctx.frontier_cells[keep])
            edge_index[1, N_WAYPOINT_EDGES:m] = target
            edge_attr[N_WAYPOINT_EDGES:m, 0] = dist
        edge_mask = np.zeros(self.max_edges, dtype=np.float32)
        edge_mask[:m] = 1.0
        return padded_observation(x, node_mask, edge_index, edge_attr, edge_mask, ctx.feasible)

    def _padded_edge_index(self) -> np.ndarray:
        """Every edge slot filled as if all frontier nodes were present (targets 0)."""
        tpl = getattr(self, "_edge_tpl", None)
        if tpl is None:
            tpl = self._edge_tpl = np.zeros((2, self.max_edges), dtype=np.int64)
            tpl[0, :N_WAYPOINT_EDGES] = _WP_SRC
            tpl[1, :N_WAYPOINT_EDGES] = _WP_DST
            tpl[0, N_WAYPOINT_EDGES:] = N_ACTIONS + np.arange(self.max_frontiers)
        return tpl

    def pad(self, g: ExplorationGraph) -> dict[str, np.ndarray]:
        """``g`` in the fixed-shape observation of this builder (zeros and masks after it)."""
        n, m = g.x.shape[0], g.edge_index.shape[1]
        x = np.zeros((self.max_nodes, self.n_features), dtype=np.float32)
        x[:n] = g.x
        node_mask = np.zeros(self.max_nodes, dtype=np.float32)
        node_mask[:n] = 1.0
        edge_index = np.zeros((2, self.max_edges), dtype=np.int64)
        edge_index[:, :m] = g.edge_index
        edge_attr = np.zeros((self.max_edges, self.edge_dim), dtype=np.float32)
        edge_attr[:m] = g.edge_attr
        edge_mask = np.zeros(self.max_edges, dtype=np.float32)
        edge_mask[:m] = 1.0
        return padded_observation(x, node_mask, edge_index, edge_attr, edge_mask, g.feasible)


@dataclass
class ExplorationGraph:
    """One exploration graph without padding (what ``GraphBuilder.pad`` lays out)."""

    x: np.ndarray
    """(n, F) float32 node features; node k < 9 is the waypoint of action k."""
    edge_index: np.ndarray
    """(2, m) int64 (source, target)."""
    edge_attr: np.ndarray
    """(m, edge_dim) float32."""
    feasible: np.ndarray
    """(9,) bool moves the safety filter keeps."""


def edge_arrays(nf: int, waypoint_attr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edge arrays of a graph with ``nf`` frontier nodes: the 72 waypoint <-> waypoint edges
    (attributes ``waypoint_attr``, (72, D)), then one edge from each frontier node, whose
    target and attributes the caller fills in."""
    global _EDGE_INDEX_TPL
    ne = N_WAYPOINT_EDGES
    if _EDGE_INDEX_TPL.shape[1] < ne + nf:  # grown on demand, copied per graph
        cap = max(nf, 256)
        _EDGE_INDEX_TPL = np.empty((2, ne + cap), dtype=np.int64)
        _EDGE_INDEX_TPL[0, :ne] = _WP_SRC
        _EDGE_INDEX_TPL[1, :ne] = _WP_DST
        _EDGE_INDEX_TPL[0, ne:] = N_ACTIONS + np.arange(cap)
        _EDGE_INDEX_TPL[1, ne:] = 0
    edge_attr = np.empty((ne + nf, waypoint_attr.shape[1]), dtype=np.float32)
    edge_attr[:ne] = waypoint_attr
    return _EDGE_INDEX_TPL[:, : ne + nf].copy(), edge_attr


_EDGE_INDEX_TPL = np.empty((2, 0), dtype=np.int64)


def padded_observation(
    x: np.ndarray,
    node_mask: np.ndarray,
    edge_index: np.ndarray,
    edge_attr: np.ndarray,
    edge_mask: np.ndarray,
    feasible: np.ndarray,
) -> dict[str, np.ndarray]:
    """The observation dict every graph builder returns (the grid world env's space keys)."""
    return {
        "x": x,
        "node_mask": node_mask,
        "edge_index": edge_index,
        "edge_attr": edge_attr,
        "edge_mask": edge_mask,
        "action_mask": feasible.astype(np.float32),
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
