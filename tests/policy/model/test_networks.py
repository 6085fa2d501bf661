"""GATv2 networks: action mapping, padding, critic averaging, attention access."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from trailblaze.policy.explorers.classical import FrontierExplorer
from trailblaze.policy.graph.extended import N_FEATURES
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.model.networks import (
    PAPER_NET,
    ActorCritic,
    move_mask,
    to_batch,
    trailblaze_net,
)

torch.set_num_threads(1)


def _observations(observation: str, n: int = 3) -> list[dict[str, np.ndarray]]:
    env = GridExploreEnv(observation=observation, max_frontiers=64)
    obs, _ = env.reset(seed=3)
    out, fe = [], FrontierExplorer()
    for t in range(40):
        obs, *_ = env.step(fe.act(env.view()))
        if t % 13 == 0:
            out.append(obs)
    return out[:n]


def _tensors(obs: list[dict[str, np.ndarray]]) -> dict[str, torch.Tensor]:
    return {k: torch.as_tensor(np.stack([o[k] for o in obs])) for k in obs[0]}


def _net(observation: str) -> ActorCritic:
    torch.manual_seed(0)
    cfg = PAPER_NET if observation == "paper" else trailblaze_net(N_FEATURES, 2)
    return ActorCritic(cfg).eval()


def test_paper_architecture_matches_table():
    ac = _net("paper")
    for stack, out in ((ac.policy.gnn, 1), (ac.critic.gnn, 16)):
        c1, c2 = stack.conv1, stack.conv2
        assert (c1.in_channels, c1.out_channels, c1.heads) == (8, 16, 4)
        assert (c2.in_channels, c2.out_channels, c2.heads) == (64, out, 1)
        assert stack.conv1.lin_edge.in_channels == 1
    assert ac.critic.value.in_features == 16 and ac.critic.value.out_features == 1
    shared = {id(p) for p in ac.policy.parameters()} & {id(p) for p in ac.critic.parameters()}
    assert not shared


def _permute(o: dict[str, np.ndarray], rng: np.random.Generator, extra_pad: int):
    """Shuffle every node (waypoints included), pad further with junk; return obs, waypoints."""
    n = len(o["node_mask"])
    m = n + extra_pad
    perm = rng.permutation(m)  # old node i -> new slot perm[i]
    x = rng.random((m, o["x"].shape[1])).astype(np.float32) * 5  # junk in padding
    mask = np.zeros(m, np.float32)
    x[perm[:n]] = o["x"]
    mask[perm[:n]] = o["node_mask"]
    e = len(o["edge_mask"])
    ei = rng.integers(0, m, (2, e + extra_pad))
    ea = rng.random((e + extra_pad, o["edge_attr"].shape[1])).astype(np.float32)
    em = np.zeros(e + extra_pad, np.float32)
    eperm = rng.permutation(e + extra_pad)
    ei[:, eperm[:e]] = perm[o["edge_index"]]
    ea[eperm[:e]] = o["edge_attr"]
    em[eperm[:e]] = o["edge_mask"]
    # junk edges also from/to valid nodes, masked off
    new = {"x": x, "node_mask": mask, "edge_index": ei, "edge_attr": ea, "edge_mask": em,
           "action_mask": o["action_mask"]}
    return new, perm[:9]


@pytest.mark.parametrize("observation", ["paper", "trailblaze"])
def test_action_logits_fixed_under_node_permutation_and_padding(observation):
    ac = _net(observation)
    obs = _observations(observation)
    with torch.no_grad():
        ref, _ = ac.policy(to_batch(_tensors(obs)))
        ref_v = ac.critic(to_batch(_tensors(obs)))
        rng = np.random.default_rng(0)
        perm = [_permute(o, rng, extra_pad=17) for o in obs]
        t = _tensors([p for p, _ in perm])
        wp = torch.as_tensor(np.stack([w for _, w in perm]))
        got, _ = ac.policy(to_batch(t, waypoint=wp))
        got_v = ac.critic(to_batch(t, waypoint=wp))
    torch.testing.assert_close(got, ref, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(got_v, ref_v, atol=1e-5, rtol=1e-5)
    # A different permutation of actions does change the answer (the test can fail).
    p = torch.softmax(ref, 1)
    assert not torch.allclose(p, p[:, torch.arange(8, -1, -1)])


def test_padded_nodes_send_and_receive_nothing():
    ac = _net("paper")
    obs = _observations("paper")
    t = _tensors(obs)
    junk = {k: v.clone() for k, v in t.items()}
    pad = junk["node_mask"] == 0
    junk["x"][pad] = 7.0
    epad = junk["edge_mask"] == 0
    junk["edge_index"] = torch.where(epad.unsqueeze(1), 0, junk["edge_index"])  # into node 0
    junk["edge_attr"][epad] = 99.0
    with torch.no_grad():
        a, _ = ac.policy(to_batch(t))
        b, _ = ac.policy(to_batch(junk))
    torch.testing.assert_close(a, b)
    g = to_batch(t)
    assert g.x.shape[0] == int(t["node_mask"].sum())


def test_batch_equals_single_graphs():
    ac = _net("trailblaze")
    obs = _observations("trailblaze")
    with torch.no_grad():
        batched, _ = ac.policy(to_batch(_tensors(obs)))
        single = torch.cat([ac.policy(to_batch(_tensors([o])))[0] for o in obs])
    torch.testing.assert_close(batched, single, atol=1e-5, rtol=1e-5)


def test_critic_averages_waypoint_outputs():
    ac = _net("paper")
    g = to_batch(_tensors(_observations("paper")))
    with torch.no_grad():
        h, _ = ac.critic.gnn(g)
        manual = ac.critic.value(h[g.waypoints].mean(dim=1)).squeeze(-1)
        v = ac.critic(g)
    torch.testing.assert_close(v, manual)
    assert v.shape == (3,)


def test_attention_weights_returned_per_layer():
    ac = _net("paper")
    g = to_batch(_tensors(_observations("paper", 1)))
    _, att = ac.policy(g, attention=True)
    assert len(att) == 2
    (ei1, a1), (ei2, a2) = att
    assert a1.shape == (ei1.shape[1], 4) and a2.shape == (ei2.shape[1], 1)
    # Softmax over each target's incoming edges sums to one.
    sums = torch.zeros(g.x.shape[0]).index_add_(0, ei1[1], a1[:, 0])
    torch.testing.assert_close(sums, torch.ones_like(sums), atol=1e-5, rtol=1e-5)


def test_masking_policy_gives_infeasible_moves_no_probability():
    ac = _net("trailblaze")
    t = _tensors(_observations("trailblaze"))
    with torch.no_grad():
        logits, _ = ac.policy(to_batch(t))
    p = torch.softmax(logits, 1)
    allowed = move_mask(t["action_mask"] > 0.5)
    assert torch.all(p[~allowed] == 0)
    torch.testing.assert_close(p.sum(1), torch.ones(3))
