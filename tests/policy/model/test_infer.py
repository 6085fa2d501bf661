"""Fast paths: ``networks.gatv2`` vs PyG's GATv2Conv, numpy inference vs torch, graph helpers."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from trailblaze.policy.explorers.classical import FrontierExplorer
from trailblaze.policy.graph.extended import N_FEATURES, _window_share, free_graph
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN
from trailblaze.policy.model.infer import CompactGraph, NumpyPolicy
from trailblaze.policy.model.networks import (
    PAPER_NET,
    ActorCritic,
    GATStack,
    to_batch,
    trailblaze_net,
)

torch.set_num_threads(1)


def _observations(observation: str, n: int = 4, seed: int = 3) -> list[dict[str, np.ndarray]]:
    env = GridExploreEnv(observation=observation, max_frontiers=64)
    obs, _ = env.reset(seed=seed)
    out, fe = [], FrontierExplorer()
    for t in range(60):
        obs, *_ = env.step(fe.act(env.view()))
        if t % 15 == 0:
            out.append(obs)
    return out[:n]


def _tensors(obs):
    return {k: torch.as_tensor(np.stack([o[k] for o in obs])) for k in obs[0]}


def _net(observation: str, seed: int = 0) -> ActorCritic:
    torch.manual_seed(seed)
    cfg = PAPER_NET if observation == "paper" else trailblaze_net(N_FEATURES, 2)
    ac = ActorCritic(cfg)
    with torch.no_grad():  # larger attention vectors than glorot's, so softmaxes are not flat
        for p in ac.parameters():
            p.mul_(3.0)
    return ac


def _run(ac: ActorCritic, g, reference: bool):
    old = GATStack.reference
    GATStack.reference = reference
    try:
        ac.zero_grad()
        logits, att = ac.policy(g, attention=True)
        v = ac.critic(g)
        finite = torch.isfinite(logits)
        loss = (logits[finite] ** 2).sum() + torch.log_softmax(logits, 1)[finite].sum() + v.sum()
        loss.backward()
        grads = [p.grad.clone() for p in ac.parameters()]
    finally:
        GATStack.reference = old
    return logits.detach(), v.detach(), att, grads


@pytest.mark.parametrize("observation", ["paper", "trailblaze"])
def test_gatv2_matches_pyg_forward_and_gradients(observation):
    ac = _net(observation)
    g = to_batch(_tensors(_observations(observation)))
    assert g.solo.numel() > 0 and g.multi.numel() > 0  # both code paths exercised
    ref = _run(ac, g, reference=True)
    got = _run(ac, g, reference=False)
    finite = torch.isfinite(ref[0])
    assert torch.equal(finite, torch.isfinite(got[0]))
    torch.testing.assert_close(got[0][finite], ref[0][finite], atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(got[1], ref[1], atol=1e-5, rtol=1e-5)
    for (ei_a, a_a), (ei_b, a_b) in zip(got[2], ref[2], strict=True):
        assert torch.equal(ei_a, ei_b)
        torch.testing.assert_close(a_a, a_b, atol=1e-6, rtol=1e-5)
    for ga, gb in zip(got[3], ref[3], strict=True):
        torch.testing.assert_close(ga, gb, atol=1e-4, rtol=1e-4)
    assert any(float(gr.abs().sum()) > 0 for gr in got[3])


@pytest.mark.parametrize("observation", ["paper", "trailblaze"])
def test_numpy_policy_matches_torch(observation):
    ac = _net(observation, seed=1).eval()
    obs = _observations(observation, seed=5)
    fast = NumpyPolicy(ac.policy)
    for batch in ([obs[0]], obs):
        with torch.no_grad():
            ref, att_ref = ac.policy(to_batch(_tensors(batch)), attention=True)
        got, att = fast.logits(CompactGraph.from_observations(batch))
        ref = ref.numpy()
        assert np.array_equal(np.isfinite(got), np.isfinite(ref))
        ok = np.isfinite(ref)
        np.testing.assert_allclose(got[ok], ref[ok], atol=1e-5, rtol=1e-5)
        assert len(att) == len(att_ref) == 2
        for (ei, a), (ei_r, a_r) in zip(att, att_ref, strict=True):
            np.testing.assert_array_equal(ei, ei_r.numpy())
            np.testing.assert_allclose(a, a_r.numpy(), atol=1e-6, rtol=1e-5)


def test_compact_graph_general_layout_matches_prefix_layout():
    """Frontier nodes shuffled, junk in padding and masked edges: same logits."""
    ac = _net("trailblaze", seed=2).eval()
    fast = NumpyPolicy(ac.policy)
    o = _observations("trailblaze", n=1)[0]
    rng = np.random.default_rng(0)
    n = int(o["node_mask"].sum())
    m = len(o["node_mask"])
    perm = np.arange(m)
    perm[9:] = 9 + rng.permutation(m - 9)  # waypoints stay nodes 0..8
    x = rng.random(o["x"].shape).astype(np.float32) * 7
    mask = np.zeros(m, np.float32)
    x[perm[:n]] = o["x"][:n]
    mask[perm[:n]] = 1.0
    e = int(o["edge_mask"].sum())
    ei = rng.integers(0, m, o["edge_index"].shape)
    ea = rng.random(o["edge_attr"].shape).astype(np.float32)
    em = np.zeros_like(o["edge_mask"])
    ei[:, :e] = perm[o["edge_index"][:, :e]]
    ea[:e] = o["edge_attr"][:e]
    em[:e] = 1.0
    junk = dict(o, x=x, node_mask=mask, edge_index=ei, edge_attr=ea, edge_mask=em)
    a, _ = fast.logits(CompactGraph.from_observations([o]))
    b, _ = fast.logits(CompactGraph.from_observations([junk]))
    np.testing.assert_allclose(a, b, atol=1e-6)


def test_gnn_explorer_numpy_and_torch_paths_agree():
    from trailblaze.policy.explorers.gnn import load_gnn_explorer

    ex = load_gnn_explorer("sga")
    env = GridExploreEnv(observation="trailblaze")
    env.reset(seed=11)
    for _ in range(40):
        g = ex._graph(env.view())
        p = ex._probs([g], attention=False)
        q = ex._probs_torch([ex.builder.pad(g)], attention=False)
        np.testing.assert_allclose(p, q, atol=1e-5)
        env.step(int(np.argmax(p[0])))


def test_compact_graph_of_a_batch_matches_one_by_one():
    from trailblaze.policy.graph.extended import ExtendedGraphBuilder

    ac = _net("trailblaze", seed=3).eval()
    fast = NumpyPolicy(ac.policy)
    env = GridExploreEnv(observation="trailblaze")
    env.reset(seed=2)
    builder, graphs = ExtendedGraphBuilder(), []
    for t in range(30):
        view = env.view()
        if t % 7 == 0:
            graphs.append(builder.graph(view.context, view.visits))
        env.step(FrontierExplorer().act(view))
    together, _ = fast.logits(CompactGraph.from_graphs(graphs))
    alone = np.concatenate([fast.logits(CompactGraph.from_graphs([g]))[0] for g in graphs])
    padded = fast.logits(CompactGraph.from_observations([builder.pad(g) for g in graphs]))[0]
    np.testing.assert_allclose(together, alone, atol=1e-6)
    np.testing.assert_allclose(together, padded, atol=1e-6)


def _reference_free_graph(state: np.ndarray) -> set[tuple[int, int]]:
    rows, cols = state.shape
    edges = set()
    for i in range(rows):
        for j in range(cols):
            if state[i, j] != FREE:
                continue
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    a, b = i + di, j + dj
                    if (di, dj) == (0, 0) or not (0 <= a < rows and 0 <= b < cols):
                        continue
                    if state[a, b] != FREE:
                        continue
                    if di and dj and state[a, j] != FREE and state[i, b] != FREE:
                        continue
                    edges.add((i * cols + j, a * cols + b))
    return edges


def test_free_graph_moves_follow_the_filter_rules():
    rng = np.random.default_rng(4)
    for shape in ((7, 9), (12, 5)):
        state = rng.choice([FREE, OCCUPIED, UNKNOWN], size=shape, p=[0.6, 0.25, 0.15])
        g = free_graph(state.astype(np.int8))
        coo = g.tocoo()
        got = set(zip(coo.row.tolist(), coo.col.tolist(), strict=True))
        assert got == _reference_free_graph(state)
        assert len(coo.row) == g.nnz  # no duplicates


def test_window_share_matches_brute_force():
    rng = np.random.default_rng(1)
    for _ in range(20):
        mask = rng.random((11, 14)) < 0.4
        cells = np.stack([rng.integers(-1, 12, 30), rng.integers(-1, 15, 30)], axis=1)
        got = _window_share(mask, cells, 3)
        for (i, j), s in zip(cells, got, strict=True):
            win = mask[max(i - 3, 0) : i + 4, max(j - 3, 0) : j + 4]
            assert s == pytest.approx(win.sum() / 49)
