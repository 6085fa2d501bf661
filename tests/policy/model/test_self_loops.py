"""The self-loops ``to_batch`` adds once per batch equal the ones PyG's ``GATv2Conv`` adds
itself (``add_self_loops=True, fill_value="mean"``), on real exploration graphs."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch_geometric.nn import GATv2Conv

from trailblaze.policy.explorers.classical import FrontierExplorer
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.model.networks import to_batch


def _batch(observation: str) -> dict[str, torch.Tensor]:
    env = GridExploreEnv(observation=observation, max_frontiers=64)
    obs, _ = env.reset(seed=11)
    kept, fe = [], FrontierExplorer()
    for t in range(30):
        obs, *_ = env.step(fe.act(env.view()))
        if t % 10 == 9:
            kept.append(obs)
    return {k: torch.as_tensor(np.stack([o[k] for o in kept])) for k in kept[0]}


@pytest.mark.parametrize("observation", ["paper", "trailblaze"])
def test_batch_self_loops_equal_gatv2conv_own(observation: str) -> None:
    g = to_batch(_batch(observation))
    n = g.x.shape[0]
    raw_index, raw_attr = g.edge_index[:, :-n], g.edge_attr[:-n]  # the last n edges: the loops
    loops = g.edge_index[:, -n:]
    assert torch.equal(loops[0], torch.arange(n)) and torch.equal(loops[1], torch.arange(n))
    assert not bool((raw_index[0] == raw_index[1]).any())  # the builders add no loop of their own
    torch.manual_seed(0)
    f, d = g.x.shape[1], g.edge_attr.shape[1]
    pyg = GATv2Conv(f, 16, heads=4, edge_dim=d, add_self_loops=True, fill_value="mean")
    ours = GATv2Conv(f, 16, heads=4, edge_dim=d, add_self_loops=False)
    ours.load_state_dict(pyg.state_dict())
    want, (w_index, w_alpha) = pyg(g.x, raw_index, raw_attr, return_attention_weights=True)
    got, (g_index, g_alpha) = ours(g.x, g.edge_index, g.edge_attr, return_attention_weights=True)
    torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6)
    # The same edges with the same attention, whatever order each side keeps them in.
    key = lambda ei: ei[0] * n + ei[1]  # noqa: E731
    wo, go = torch.argsort(key(w_index)), torch.argsort(key(g_index))
    assert torch.equal(w_index[:, wo], g_index[:, go])
    torch.testing.assert_close(g_alpha[go], w_alpha[wo], rtol=1e-5, atol=1e-6)


def test_a_wrong_loop_attribute_is_caught() -> None:
    """The comparison above can fail: loops with attribute 0 instead of the mean differ."""
    g = to_batch(_batch("paper"))
    n = g.x.shape[0]
    torch.manual_seed(0)
    pyg = GATv2Conv(8, 16, heads=4, edge_dim=1, add_self_loops=True, fill_value="mean")
    ours = GATv2Conv(8, 16, heads=4, edge_dim=1, add_self_loops=False)
    ours.load_state_dict(pyg.state_dict())
    zeros = g.edge_attr.clone()
    zeros[-n:] = 0.0
    want = pyg(g.x, g.edge_index[:, :-n], g.edge_attr[:-n])
    assert not torch.allclose(ours(g.x, g.edge_index, zeros), want, atol=1e-4)
