"""The grid world's observations are bit-identical to stored episodes (speed-ups change no bit)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv

DATA = Path(__file__).parents[2] / "data" / "grid_replay.npz"
"""Written by ``scripts/grid_replay_data.py`` from the code before the grid-world speed-up."""


@pytest.fixture(scope="module")
def stored() -> dict[str, np.ndarray]:
    with np.load(DATA) as d:
        return dict(d)


@pytest.mark.parametrize("kind", ["paper", "trailblaze"])
@pytest.mark.parametrize("episode", [0, 1, 2])
def test_replayed_observations_are_bit_identical(stored, kind: str, episode: int) -> None:
    moves = stored[f"moves_{episode}"]
    pre = f"{kind}_{episode}_"
    nn, ne = stored[pre + "n_nodes"], stored[pre + "n_edges"]
    node_at, edge_at = np.concatenate([[0], np.cumsum(nn)]), np.concatenate([[0], np.cumsum(ne)])
    env = GridExploreEnv(GridEnvConfig(observation=kind, terminate_on_coverage=False))
    obs = env.reset(seed=1717 + episode)[0]
    scanned = 0
    for t in range(len(moves) + 1):
        if t:
            obs, r, _, _, info = env.step(int(moves[t - 1]))
            assert r == stored[pre + "reward"][t - 1], f"reward differs at step {t}"
            scanned += info["n_discovered"] > 0
        n, m = int(nn[t]), int(ne[t])
        x = np.zeros_like(obs["x"])
        x[:n] = stored[pre + "x"][node_at[t] : node_at[t + 1]]
        ei = np.zeros_like(obs["edge_index"])
        ei[:, :m] = stored[pre + "edge_index"][:, edge_at[t] : edge_at[t + 1]]
        ea = np.zeros_like(obs["edge_attr"])
        ea[:m] = stored[pre + "edge_attr"][edge_at[t] : edge_at[t + 1]]
        want = {"x": x, "edge_index": ei, "edge_attr": ea,
                "node_mask": (np.arange(len(x)) < n).astype(np.float32),
                "edge_mask": (np.arange(ei.shape[1]) < m).astype(np.float32),
                "action_mask": stored[pre + "action_mask"][t]}
        for key, value in want.items():
            assert obs[key].dtype == value.dtype and obs[key].shape == value.shape, key
            assert obs[key].tobytes() == value.tobytes(), f"{key} differs at step {t}"
    assert scanned > len(moves) // 4, "the stored walk should discover cells on many steps"
