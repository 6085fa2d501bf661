"""Fused GATv2 attention vs PyG's GATv2Conv, the eager formula and the shipped models."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch_geometric.nn import GATv2Conv

from trailblaze.policy.explorers.classical import FrontierExplorer
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.model.checkpoints import load_checkpoint
from trailblaze.policy.model.networks import GATStack, GraphBatch, gatv2, to_batch
from trailblaze.resources import CHECKPOINT_DIR

torch.set_num_threads(1)


def _random_graph(rng: np.random.Generator, n: int, e: int, edge_dim: int,
                  in_ch: int) -> GraphBatch:
    """Random edges (repeats allowed) plus a self-loop on every node: some targets have one
    incoming edge (their loop), the others several."""
    src = rng.integers(0, n, e)
    dst = rng.integers(0, n // 2, e)  # half the nodes only ever receive their self-loop
    loops = np.arange(n)
    ei = torch.as_tensor(np.stack([np.r_[src, loops], np.r_[dst, loops]]))
    attr = torch.as_tensor(rng.uniform(0, 3, (e + n, edge_dim)), dtype=torch.float32)
    x = torch.as_tensor(rng.normal(size=(n, in_ch)), dtype=torch.float32)
    return GraphBatch(x=x, edge_index=ei, edge_attr=attr,
                      waypoints=torch.zeros(1, 9, dtype=torch.long),
                      action_mask=torch.ones(1, 9, dtype=torch.bool))


def _grads(conv: GATv2Conv, x: torch.Tensor, out: torch.Tensor, w: torch.Tensor):
    (out * w).sum().backward()
    grads = [x.grad.clone()] + [p.grad.clone() for p in conv.parameters()]
    conv.zero_grad()
    x.grad = None
    return grads


@pytest.mark.parametrize(("in_ch", "out_ch", "heads", "edge_dim", "concat"),
                         [(8, 16, 4, 1, True), (64, 1, 1, 1, True), (64, 16, 1, 2, True),
                          (12, 8, 3, 2, False)])
def test_fused_gatv2_matches_pyg_forward_and_gradients(in_ch, out_ch, heads, edge_dim, concat):
    rng = np.random.default_rng(in_ch * 100 + out_ch)
    torch.manual_seed(in_ch + heads)
    conv = GATv2Conv(in_ch, out_ch, heads=heads, edge_dim=edge_dim, add_self_loops=False,
                     concat=concat)
    with torch.no_grad():  # sharper softmaxes than glorot's
        conv.att.mul_(3.0)
    g = _random_graph(rng, 60, 300, edge_dim, in_ch)
    assert g.solo.numel() > 0 and g.multi.numel() > 0
    x = g.x.clone().requires_grad_(True)
    w = torch.as_tensor(rng.normal(size=(60, out_ch * (heads if concat else 1))),
                        dtype=torch.float32)
    assert GATStack.fused
    got, alpha = gatv2(conv, x, g, attention=True)
    got_grads = _grads(conv, x, got, w)
    ref, (_, ref_alpha) = conv(x, g.edge_index, g.edge_attr, return_attention_weights=True)
    ref_grads = _grads(conv, x, ref, w)
    torch.testing.assert_close(got, ref, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(alpha, ref_alpha, atol=1e-6, rtol=1e-5)
    for a, b in zip(got_grads, ref_grads, strict=True):
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-4)
    GATStack.fused = False
    try:
        eager, _ = gatv2(conv, x, g)
    finally:
        GATStack.fused = True
    torch.testing.assert_close(got, eager, atol=1e-5, rtol=1e-5)


def _observations(observation: str, max_frontiers: int) -> dict[str, torch.Tensor]:
    env = GridExploreEnv(observation=observation, max_frontiers=max_frontiers)
    obs, _ = env.reset(seed=11)
    out, fe = [], FrontierExplorer()
    for t in range(80):
        obs, *_ = env.step(fe.act(env.view()))
        if t % 10 == 0:
            out.append(obs)
    return {k: torch.as_tensor(np.stack([o[k] for o in out])) for k in out[0]}


@pytest.mark.parametrize("name", ["sga", "sga-paper"])
def test_shipped_checkpoints_give_pyg_logits_and_values(name):
    ac, meta = load_checkpoint(CHECKPOINT_DIR / f"{name}.pt")
    g = to_batch(_observations(meta["observation"], meta["max_frontiers"]))
    results = []
    for reference in (True, False):
        GATStack.reference = reference
        try:
            with torch.no_grad():
                results.append((ac.policy(g)[0], ac.critic(g)))
        finally:
            GATStack.reference = False
    (ref_logits, ref_v), (logits, v) = results
    finite = torch.isfinite(ref_logits)
    assert finite.any() and torch.equal(finite, torch.isfinite(logits))
    torch.testing.assert_close(logits[finite], ref_logits[finite], atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(v, ref_v, atol=1e-5, rtol=1e-5)
