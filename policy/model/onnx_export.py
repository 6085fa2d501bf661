"""ONNX export of a trained policy: the unpadded graph in, the 9 move logits and the value out.

``ExportPolicy`` is ``ActorCritic`` rewritten for an exporter: one graph (no batch, no padding),
self-loops added inside the model, and the ``networks.gatv2`` formula over every edge with
gather (``index_select``) and scatter (``scatter_add``, ``scatter_reduce`` amax) ops only, so node
and edge counts stay dynamic. ``export_onnx`` writes it with the TorchScript exporter and
stores the observation contract in the model's ``metadata_props`` (docs/ONNX.md).
``tests/policy/model/test_export.py`` checks it against the torch and numpy policies.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from pathlib import Path

import torch
from torch import Tensor, nn
from torch_geometric.nn import GATv2Conv

from trailblaze.policy.graph.extended import DIST_SCALE, EDGE_SCALE, EXTRA_FEATURES, UNREACHABLE
from trailblaze.policy.graph.gain_clusters import V2_FEATURES
from trailblaze.policy.mapping.actions import N_ACTIONS, NULL_ACTION
from trailblaze.policy.model.networks import ActorCritic, GATStack

OPSET = 18
"""ONNX opset: ``ScatterElements`` with ``reduction="max"`` needs 18."""
ONNX_FORMAT = 1
"""Version of the input/output contract below, stored as ``trailblaze.format``."""
INPUTS = ("x", "edge_index", "edge_attr", "action_mask")
OUTPUTS = ("logits", "value")
PAPER_FEATURE_NAMES = (
    "is_agent", "is_traversable_waypoint", "is_blocked_waypoint", "is_frontier",
    "free_share", "unknown_share", "occupied_share", "frontier_share",
)
"""The paper's 8 node features (``policy.graph.paper``), in column order."""
EDGE_ATTR_NAMES = {
    "paper": ("distance_cells",),
    "trailblaze": ("euclidean_cells_div_10", "path_moves_div_10"),
    "trailblaze-v2": ("euclidean_cells_div_10", "path_moves_div_10"),
}
"""Edge attribute columns per observation kind (``policy.graph.paper`` / ``.extended``)."""
NODE_LAYOUT = ("nodes 0-8: waypoint of move k = 3*(di+1)+(dj+1) (node 4: the agent's cell); "
               "then one node per frontier cell")


class ExportError(ValueError):
    """A policy that cannot be exported; ``str`` is one line."""


def feature_names(observation: str) -> tuple[str, ...]:
    """Node feature columns of an observation kind, in order."""
    if observation == "trailblaze-v2":
        return PAPER_FEATURE_NAMES + EXTRA_FEATURES + V2_FEATURES
    return PAPER_FEATURE_NAMES + (EXTRA_FEATURES if observation == "trailblaze" else ())


def _segment_sum(base: Tensor, dst: Tensor, values: Tensor) -> Tensor:
    """``base.index_add(0, dst, values)`` as ``scatter_add`` (ONNX ``ScatterElements`` with
    ``reduction="add"``): the exporter's ``index_add`` drops repeated indices."""
    idx = dst.view((-1,) + (1,) * (values.dim() - 1)).expand_as(values)
    return base.scatter_add(0, idx, values)


def _gatv2(conv: GATv2Conv, x: Tensor, src: Tensor, dst: Tensor, attr: Tensor) -> Tensor:
    """``networks.gatv2`` on every edge (a target's only edge gets alpha exp(0) / 1 = 1)."""
    heads, ch = conv.heads, conv.out_channels
    n = x.shape[0]
    x_l = nn.functional.linear(x, conv.lin_l.weight, conv.lin_l.bias).view(-1, heads, ch)
    x_r = nn.functional.linear(x, conv.lin_r.weight, conv.lin_r.bias).view(-1, heads, ch)
    x_j = x_l.index_select(0, src)
    e = nn.functional.linear(attr, conv.lin_edge.weight).view(-1, heads, ch)
    z = nn.functional.leaky_relu(x_j + x_r.index_select(0, dst) + e, conv.negative_slope)
    score = (z * conv.att).sum(dim=-1)  # (E, heads)
    idx = dst.unsqueeze(1).expand(-1, heads)
    top = torch.full_like(x_l[:, :, 0], float("-inf")).scatter_reduce(0, idx, score, "amax")
    w = (score - top.index_select(0, dst)).exp()
    den = _segment_sum(torch.zeros_like(x_l[:, :, 0]), dst, w) + 1e-16
    alpha = w / den.index_select(0, dst)
    out = _segment_sum(torch.zeros_like(x_l), dst, x_j * alpha.unsqueeze(-1))
    out = out.reshape(n, heads * ch) if conv.concat else out.mean(dim=1)
    return out + conv.bias if conv.bias is not None else out


def _stack(gnn: GATStack, x: Tensor, src: Tensor, dst: Tensor, attr: Tensor) -> Tensor:
    """``GATStack.forward(..., waypoints=True)`` of one graph: (9, out) at the waypoints."""
    h = torch.relu(_gatv2(gnn.conv1, x, src, dst, attr))
    if gnn.conv_mid is not None:
        h = h + torch.relu(_gatv2(gnn.conv_mid, h, src, dst, attr))
    h = _gatv2(gnn.conv2, h, src, dst, attr)[:N_ACTIONS]
    if gnn.head is not None:
        h = gnn.head(torch.cat([torch.relu(h), x[:N_ACTIONS]], dim=-1))
    return h


class ExportPolicy(nn.Module):
    """(x (N, F), edge_index (2, E), edge_attr (E, D), action_mask (9,)) -> (logits (9,),
    value (1,)): the policy and critic of an ``ActorCritic`` on one unpadded graph."""

    def __init__(self, ac: ActorCritic) -> None:
        super().__init__()
        self.policy = ac.policy.gnn
        self.critic = ac.critic.gnn
        self.value = ac.critic.value
        self.mask_infeasible = bool(ac.cfg.mask_infeasible)
        self.register_buffer("null", torch.arange(N_ACTIONS) == NULL_ACTION)

    def forward(self, x: Tensor, edge_index: Tensor, edge_attr: Tensor,
                action_mask: Tensor) -> tuple[Tensor, Tensor]:
        n = x.shape[0]
        src, dst = edge_index[0], edge_index[1]
        # Self-loops with the mean attribute of the node's incoming edges (``to_batch``).
        loop_sum = _segment_sum(torch.zeros_like(x[:, :1]).expand(-1, edge_attr.shape[1]),
                                dst, edge_attr)
        deg = _segment_sum(torch.zeros_like(x[:, 0]), dst, torch.ones_like(edge_attr[:, 0]))
        loops = torch.arange(n, dtype=edge_index.dtype)
        src = torch.cat([src, loops])
        dst = torch.cat([dst, loops])
        attr = torch.cat([edge_attr, loop_sum / deg.clamp(min=1.0).unsqueeze(1)])
        logits = _stack(self.policy, x, src, dst, attr)[:, 0]
        if self.mask_infeasible:  # ``networks.move_mask``
            feasible = action_mask > 0.5
            other = feasible & ~self.null
            any_other = other.any()
            keep = (self.null & ~any_other) | (~self.null & feasible & any_other)
            logits = logits.masked_fill(~keep, float("-inf"))
        value = self.value(_stack(self.critic, x, src, dst, attr).mean(dim=0))
        return logits, value


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def metadata(meta: dict, source: Path, version: str) -> dict[str, str]:
    """The ``metadata_props`` of an exported policy (all strings; docs/ONNX.md)."""
    obs = str(meta.get("observation", "paper"))
    return {
        "trailblaze.format": str(ONNX_FORMAT),
        "trailblaze.version": version,
        "observation": obs,
        "k": str(int(meta.get("k", 3))),
        "max_frontiers": str(int(meta.get("max_frontiers", 256))),
        "node_features": ",".join(feature_names(obs)),
        "edge_attributes": ",".join(EDGE_ATTR_NAMES[obs]),
        "node_layout": NODE_LAYOUT,
        "edges": ("72 waypoint<->waypoint edges (every ordered pair, source-major), then one "
                  "edge frontier -> waypoint per frontier node; no self-loops (the model adds "
                  "them)"),
        "scales": json.dumps({"dist_scale": DIST_SCALE, "edge_scale": EDGE_SCALE,
                              "unreachable": UNREACHABLE}),
        "masked": str(bool(meta["net"].get("mask_infeasible", False))).lower(),
        "reward": str(meta.get("reward", "unknown")),
        "source_checkpoint": source.name,
        "source_sha256": sha256_file(source),
        "net": json.dumps(meta["net"], sort_keys=True),
    }


def example_inputs(ac: ActorCritic, n_frontiers: int = 5) -> tuple[Tensor, ...]:
    """A small valid graph of the network's sizes (the exporter traces it once)."""
    cfg = ac.cfg
    n = N_ACTIONS + n_frontiers
    wp = torch.tensor([(i, j) for i in range(N_ACTIONS) for j in range(N_ACTIONS) if i != j]).T
    fr = torch.stack([torch.arange(N_ACTIONS, n), torch.arange(n_frontiers) % N_ACTIONS])
    ei = torch.cat([wp, fr], dim=1)
    gen = torch.Generator().manual_seed(0)
    x = torch.rand(n, cfg.in_features, generator=gen)
    ea = torch.rand(ei.shape[1], cfg.edge_dim, generator=gen)
    return x, ei, ea, torch.ones(N_ACTIONS)


def export_onnx(ac: ActorCritic, meta: dict, source: Path, out: Path, version: str) -> Path:
    """Write ``out`` (one self-contained .onnx file, metadata included); returns it."""
    import onnx  # deferred: only exporting needs it

    model = ExportPolicy(ac).eval()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    dyn = {"x": {0: "nodes"}, "edge_index": {1: "edges"}, "edge_attr": {0: "edges"}}
    with warnings.catch_warnings(), torch.no_grad():
        warnings.simplefilter("ignore")  # the TorchScript exporter's deprecation notice
        torch.onnx.export(model, example_inputs(ac), str(out), input_names=list(INPUTS),
                          output_names=list(OUTPUTS), dynamic_axes=dyn, opset_version=OPSET,
                          dynamo=False)
    proto = onnx.load(str(out))
    if "action_mask" not in [i.name for i in proto.graph.input]:
        # An unmasked (paper) policy ignores the mask; its model still takes it (one contract).
        proto.graph.input.append(onnx.helper.make_tensor_value_info(
            "action_mask", onnx.TensorProto.FLOAT, [N_ACTIONS]))
    proto.producer_name = "trailblaze"
    proto.doc_string = ("Trailblaze exploration policy (GATv2): unpadded graph observation in, "
                        "9 move logits and the state value out; see docs/ONNX.md")
    del proto.metadata_props[:]
    for k, v in metadata(meta, Path(source), version).items():
        proto.metadata_props.add(key=k, value=v)
    onnx.checker.check_model(proto)
    onnx.save(proto, str(out))
    return out
