"""GATv2 policy and critic networks on the exploration graph (paper's and Trailblaze's).

The padded observation (``policy.gridworld.env.observation_space``) is turned into one sparse PyG
batch: the valid nodes of every graph are stacked, edge indices are offset per graph and
masked edges (or edges touching a padded node) are dropped, so padding never sends or
receives a message. Action k is read from the waypoint node of action k (node k unless a
``waypoint`` index says otherwise), so node order and padding never change which action a
logit means.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import Tensor, nn
from torch_geometric.nn import GATv2Conv

from trailblaze.policy.mapping.actions import N_ACTIONS, NULL_ACTION
from trailblaze.policy.model import fused

Attention = list[tuple[Tensor, Tensor]]
"""Per GATv2 layer: (edge_index incl. self-loops, alpha (E, heads)) in batch node indices."""


@dataclass(frozen=True)
class NetConfig:
    """Architecture hyperparameters (stored in checkpoint metadata)."""

    in_features: int = 8
    """Node feature size F."""
    edge_dim: int = 1
    """Edge attribute size."""
    hidden: int = 16
    """Per-head width of the first GATv2 layer (paper: 16)."""
    heads: int = 4
    """Heads of the first layer (paper: 4); its output is hidden * heads wide."""
    critic_out: int = 16
    """Width of the critic's second GATv2 layer, averaged over the waypoints (paper: 16)."""
    extra_layer: bool = False
    """Trailblaze: a second multi-head GATv2 layer before the output layer, with a residual."""
    skip_features: bool = False
    """Trailblaze: the second layer outputs ``hidden`` channels and an MLP head reads them
    together with the node's raw features (a skip path for the path-distance features)."""
    mask_infeasible: bool = False
    """Trailblaze: infeasible moves (and the null move while another is feasible) get no
    probability; the paper leaves every move to the safety filter."""

    def to_dict(self) -> dict:
        return asdict(self)


PAPER_NET = NetConfig()
"""The paper's networks (Table GATv2)."""


def trailblaze_net(in_features: int, edge_dim: int) -> NetConfig:
    """Ours: the paper's layer sizes plus an MLP head that also reads the raw node features."""
    return NetConfig(
        in_features=in_features, edge_dim=edge_dim, hidden=16, heads=4, critic_out=16,
        extra_layer=False, skip_features=True, mask_infeasible=True,
    )


@dataclass
class GraphBatch:
    """A sparse batch of exploration graphs."""

    x: Tensor
    """(n_nodes, F) features of the valid nodes of all graphs."""
    edge_index: Tensor
    """(2, n_edges) int64 in batch node indices (source, target), self-loops included."""
    edge_attr: Tensor
    """(n_edges, edge_dim); the last n_nodes edges are the self-loops."""
    waypoints: Tensor
    """(B, 9) int64 batch node index of the waypoint node of each action."""
    action_mask: Tensor
    """(B, 9) bool feasible moves."""
    multi: Tensor | None = None
    """Indices of the edges whose target has more than one incoming edge (see ``gatv2``)."""
    solo: Tensor | None = None
    """Indices of the other edges: the only incoming edge of their target (alpha = 1)."""

    def __post_init__(self) -> None:
        if self.multi is None:
            self.multi, self.solo = split_by_in_degree(self.edge_index, self.x.shape[0])
        src, dst = self.edge_index
        self.multi_src, self.multi_dst = src[self.multi], dst[self.multi]
        self.multi_attr = self.edge_attr[self.multi]
        self.solo_src, self.solo_dst = src[self.solo], dst[self.solo]
        # The targets of attention (x_r is only needed there) and each multi edge's row in them.
        self.multi_tgt, self.multi_dst_r = torch.unique(self.multi_dst, return_inverse=True)


def to_batch(obs: dict[str, Tensor], waypoint: Tensor | None = None) -> GraphBatch:
    """Padded Dict observation (batched, leading dim B) -> sparse batch; no loop over graphs.

    ``waypoint`` (B, 9) gives the padded node index of each action's waypoint (default: node
    k is action k, as both builders lay out their nodes).
    """
    x = obs["x"].float()
    b, n, f = x.shape
    node_keep = obs["node_mask"].reshape(b, n) > 0.5
    flat_keep = node_keep.reshape(-1)
    new_id = torch.cumsum(flat_keep.long(), 0) - 1  # padded flat index -> batch index
    ei = obs["edge_index"].long().reshape(b, 2, -1)
    ei = ei.clamp(0, n - 1) + (torch.arange(b, device=x.device) * n).view(b, 1, 1)
    src, dst = ei[:, 0].reshape(-1), ei[:, 1].reshape(-1)
    e_keep = (obs["edge_mask"].reshape(-1) > 0.5) & flat_keep[src] & flat_keep[dst]
    edge_index = torch.stack([new_id[src[e_keep]], new_id[dst[e_keep]]])
    edge_attr = obs["edge_attr"].float().reshape(b * ei.shape[-1], -1)[e_keep]
    # Self-loops once per batch, as GATv2Conv would add them per layer (fill_value="mean":
    # the mean attribute of the node's incoming edges, 0 without any).
    n_valid = int(flat_keep.sum())
    loop_attr = torch.zeros(n_valid, edge_attr.shape[1], dtype=edge_attr.dtype)
    loop_attr.index_add_(0, edge_index[1], edge_attr)
    deg = torch.bincount(edge_index[1], minlength=n_valid).clamp(min=1).unsqueeze(1)
    loops = torch.arange(n_valid, device=x.device)
    edge_index = torch.cat([edge_index, torch.stack([loops, loops])], dim=1)
    edge_attr = torch.cat([edge_attr, loop_attr / deg], dim=0)
    if waypoint is None:
        waypoint = torch.arange(N_ACTIONS, device=x.device).expand(b, N_ACTIONS)
    wp_flat = waypoint.long() + (torch.arange(b, device=x.device) * n).view(b, 1)
    return GraphBatch(
        x=x.reshape(b * n, f)[flat_keep],
        edge_index=edge_index,
        edge_attr=edge_attr,
        waypoints=new_id[wp_flat],
        action_mask=obs["action_mask"].reshape(b, N_ACTIONS) > 0.5,
    )


def split_by_in_degree(edge_index: Tensor, n_nodes: int) -> tuple[Tensor, Tensor]:
    """(edges into nodes with in-degree > 1, edges that are their target's only one)."""
    deg = torch.bincount(edge_index[1], minlength=n_nodes)
    many = deg[edge_index[1]] > 1
    return torch.nonzero(many).view(-1), torch.nonzero(~many).view(-1)


class _Linear(torch.autograd.Function):
    """``x @ W^T + b`` whose weight gradient is computed as ``(x^T @ dy)^T``: with tall
    inputs (tens of thousands of nodes or edges) and a few columns, MKL computes that
    product several times faster than ``dy^T @ x``, the order autograd uses."""

    @staticmethod
    def forward(ctx, x: Tensor, weight: Tensor, bias: Tensor | None) -> Tensor:
        ctx.save_for_backward(x, weight)
        ctx.has_bias = bias is not None
        return torch.addmm(bias, x, weight.t()) if bias is not None else x @ weight.t()

    @staticmethod
    def backward(ctx, dy: Tensor):
        x, weight = ctx.saved_tensors
        dx = dy @ weight if ctx.needs_input_grad[0] else None
        dw = (x.t() @ dy).t() if ctx.needs_input_grad[1] else None
        db = dy.sum(0) if ctx.has_bias and ctx.needs_input_grad[2] else None
        return dx, dw, db


def linear(x: Tensor, layer: nn.Module) -> Tensor:
    """``layer(x)`` for a (PyG or torch) Linear, with ``_Linear``'s faster backward."""
    return _Linear.apply(x, layer.weight, layer.bias)


def fused_ok(conv: GATv2Conv) -> bool:
    """The layer has the fused pass's shape: an edge projection without bias, no dropout."""
    return (conv.lin_edge is not None and conv.lin_edge.bias is None
            and (conv.dropout == 0 or not conv.training) and GATStack.fused)


def gatv2(conv: GATv2Conv, x: Tensor, g: GraphBatch,
          attention: bool = False) -> tuple[Tensor, Tensor | None]:
    """``conv(x, g.edge_index, g.edge_attr)`` (self-loops already in the batch), computed
    only where it is not known in advance; returns (out, alpha (E, heads)).

    A target with a single incoming edge has softmax weight exactly 1 on it (and a zero
    gradient with respect to its score), so its output is that edge's source projection;
    every frontier node of the exploration graph is such a target (its self-loop is its
    only incoming edge). Attention is computed on the other edges only, with PyG's own
    formula: x_i + x_j + W_e e, LeakyReLU, a^T ., softmax over the target's edges (max
    subtracted, +1e-16), then the alpha-weighted sum of the sources' x_j and the bias.
    ``tests/policy/model/test_networks.py`` checks outputs and gradients against
    ``GATv2Conv.forward``. Float32 CPU layers score the edges in one fused numba pass
    (``policy.model.fused``), others with the eager formula below.
    """
    heads, ch = conv.heads, conv.out_channels
    n = x.shape[0]
    x_l = linear(x, conv.lin_l).view(n, heads, ch)
    alpha_all = torch.ones(g.edge_index.shape[1], heads, dtype=x_l.dtype) if attention else None
    if fused.usable(x_l, g.multi_attr, conv.att) and fused_ok(conv):
        x_r = linear(x.index_select(0, g.multi_tgt), conv.lin_r).view(-1, heads, ch)
        out, alpha = fused.FusedAttention.apply(
            x_l, x_r, g.multi_attr, conv.lin_edge.weight, conv.att,
            (g.multi_src, g.multi_dst, g.multi_dst_r, g.solo_src, g.solo_dst),
            conv.negative_slope)
        if attention:
            alpha_all = alpha_all.index_copy(0, g.multi, alpha)
        return _finish(conv, out, n), alpha_all
    out = torch.zeros(n, heads, ch, dtype=x_l.dtype)
    if g.solo.numel():
        out = out.index_copy(0, g.solo_dst, x_l.index_select(0, g.solo_src))
    if g.multi.numel():
        m_dst = g.multi_dst
        x_r = linear(x, conv.lin_r).view(n, heads, ch)
        x_j = x_l.index_select(0, g.multi_src)
        e = linear(g.multi_attr, conv.lin_edge).view(-1, heads, ch)
        z = torch.nn.functional.leaky_relu(x_j + x_r.index_select(0, m_dst) + e,
                                           conv.negative_slope)
        score = (z * conv.att).sum(dim=-1)
        top = torch.full((n, heads), float("-inf"), dtype=score.dtype).scatter_reduce(
            0, m_dst.view(-1, 1).expand(-1, heads), score.detach(), "amax")
        w = (score - top.index_select(0, m_dst)).exp()
        den = torch.zeros(n, heads, dtype=w.dtype).index_add(0, m_dst, w) + 1e-16
        alpha = w / den.index_select(0, m_dst)
        out = out.index_add(0, m_dst, x_j * alpha.unsqueeze(-1))
        if attention:
            alpha_all = alpha_all.index_copy(0, g.multi, alpha.detach())
    return _finish(conv, out, n), alpha_all


def _finish(conv: GATv2Conv, out: Tensor, n: int) -> Tensor:
    """Heads concatenated or averaged, then the bias."""
    out = out.reshape(n, -1) if conv.concat else out.mean(dim=1)
    return out + conv.bias if conv.bias is not None else out


class GATStack(nn.Module):
    """First stage: GATv2 layers with edge attributes; returns per-node outputs of width out."""

    def __init__(self, cfg: NetConfig, out: int) -> None:
        super().__init__()
        wide = cfg.hidden * cfg.heads
        self.cfg = cfg
        # Self-loops come with the batch (``to_batch``): same result, built once, not per layer.
        kw = {"edge_dim": cfg.edge_dim, "add_self_loops": False}
        self.conv1 = GATv2Conv(cfg.in_features, cfg.hidden, heads=cfg.heads, **kw)
        self.conv_mid = (
            GATv2Conv(wide, cfg.hidden, heads=cfg.heads, **kw) if cfg.extra_layer else None
        )
        if cfg.skip_features:
            self.conv2 = GATv2Conv(wide, cfg.hidden, heads=1, **kw)
            self.head = nn.Sequential(
                nn.Linear(cfg.hidden + cfg.in_features, 2 * cfg.hidden), nn.ReLU(),
                nn.Linear(2 * cfg.hidden, out),
            )
        else:
            self.conv2 = GATv2Conv(wide, out, heads=1, **kw)
            self.head = None

    reference: bool = False
    """True: run PyG's ``GATv2Conv.forward`` (tests compare it with ``gatv2``)."""
    fused: bool = True
    """False: ``gatv2`` computes attention eagerly instead of with ``policy.model.fused``."""

    def forward(self, g: GraphBatch, attention: bool = False,
                waypoints: bool = False) -> tuple[Tensor, Attention]:
        """Per-node outputs (n_nodes, out), or with ``waypoints`` only those of the waypoint
        nodes (B, 9, out), and the attention of each layer when asked for."""
        att: Attention = []

        def conv(layer: GATv2Conv, h: Tensor) -> Tensor:
            if self.reference:
                h, (ei, alpha) = layer(h, g.edge_index, g.edge_attr, return_attention_weights=True)
            else:
                h, alpha = gatv2(layer, h, g, attention)
                ei = g.edge_index
            if attention:
                att.append((ei, alpha))
            return h

        h = torch.relu(conv(self.conv1, g.x))
        if self.conv_mid is not None:
            h = h + torch.relu(conv(self.conv_mid, h))
        h = conv(self.conv2, h)
        x = g.x
        if waypoints:
            h, x = h[g.waypoints], x[g.waypoints]
        if self.head is not None:
            h = self.head(torch.cat([torch.relu(h), x], dim=-1))
        return h, att


class PolicyNet(nn.Module):
    """pi_theta: one logit per node; the 9 waypoint logits are the Categorical over moves."""

    def __init__(self, cfg: NetConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.gnn = GATStack(cfg, 1)

    def forward(self, g: GraphBatch, attention: bool = False) -> tuple[Tensor, Attention]:
        """(B, 9) action logits (masked to -inf where the config masks moves) and attention."""
        h, att = self.gnn(g, attention, waypoints=True)
        logits = h[..., 0]
        if self.cfg.mask_infeasible:
            logits = logits.masked_fill(~move_mask(g.action_mask), float("-inf"))
        return logits, att


class CriticNet(nn.Module):
    """V_phi: separate GATv2 stack, output averaged over the 9 waypoint nodes, then Linear."""

    def __init__(self, cfg: NetConfig) -> None:
        super().__init__()
        self.gnn = GATStack(cfg, cfg.critic_out)
        self.value = nn.Linear(cfg.critic_out, 1)

    def forward(self, g: GraphBatch) -> Tensor:
        """(B,) state values."""
        h, _ = self.gnn(g, waypoints=True)
        return self.value(h.mean(dim=1)).squeeze(-1)


class ActorCritic(nn.Module):
    """The policy and the critic with disjoint parameters."""

    def __init__(self, cfg: NetConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.policy = PolicyNet(cfg)
        self.critic = CriticNet(cfg)


def move_mask(feasible: Tensor) -> Tensor:
    """Moves a masking policy may choose: feasible, and not null while another is feasible."""
    other = feasible.clone()
    other[:, NULL_ACTION] = False
    keep = feasible & other.any(dim=1, keepdim=True)
    keep[:, NULL_ACTION] = ~other.any(dim=1)
    return keep
