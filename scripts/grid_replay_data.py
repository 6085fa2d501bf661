"""Writes tests/data/grid_replay.npz: grid-world episodes (sampled moves) and their observations.

The replay test (tests/policy/gridworld/test_grid_replay.py) steps a fresh env through the stored
moves and asserts that every observation is bit-identical to the stored one, so a speed-up of
the grid world cannot change what a policy sees. Regenerate only on purpose (a deliberate change
of the observation), never to make the test pass.

Run: ``python scripts/grid_replay_data.py [--out tests/data/grid_replay.npz]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv

KINDS = ("paper", "trailblaze")
EPISODES = 3
STEPS = 300
SEED = 1717
KEYS = ("x", "node_mask", "edge_index", "edge_attr", "edge_mask", "action_mask")


def sampled_moves(rng: np.random.Generator, steps: int) -> np.ndarray:
    """Moves of a random walk with momentum (keeps its move with p = 0.8), so most steps reach
    a new cell and scan, like the exploring phase of training."""
    out = np.empty(steps, dtype=np.int64)
    a = int(rng.integers(0, 9))
    for t in range(steps):
        if rng.random() > 0.8:
            a = int(rng.integers(0, 9))
        out[t] = a
    return out


def unpadded(obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The observation without its zero padding (the padding itself is checked by the test)."""
    n = int(np.count_nonzero(obs["node_mask"]))
    m = int(np.count_nonzero(obs["edge_mask"]))
    return {"x": obs["x"][:n], "edge_index": obs["edge_index"][:, :m],
            "edge_attr": obs["edge_attr"][:m], "action_mask": obs["action_mask"]}


def record(kind: str, seed: int, moves: np.ndarray) -> dict[str, np.ndarray]:
    """One episode's observations (reset, then one per move), concatenated, with offsets."""
    env = GridExploreEnv(GridEnvConfig(observation=kind, terminate_on_coverage=False))
    obs = [env.reset(seed=seed)[0]]
    rewards = []
    for a in moves:
        o, r, *_ = env.step(int(a))
        obs.append(o)
        rewards.append(r)
    parts = [unpadded(o) for o in obs]
    return {
        "x": np.concatenate([p["x"] for p in parts]),
        "n_nodes": np.array([len(p["x"]) for p in parts]),
        "edge_index": np.concatenate([p["edge_index"] for p in parts], axis=1),
        "edge_attr": np.concatenate([p["edge_attr"] for p in parts]),
        "n_edges": np.array([p["edge_index"].shape[1] for p in parts]),
        "action_mask": np.stack([p["action_mask"] for p in parts]),
        "reward": np.asarray(rewards),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("tests/data/grid_replay.npz"))
    args = parser.parse_args(argv)
    rng = np.random.default_rng(SEED)
    arrays: dict[str, np.ndarray] = {}
    for e in range(EPISODES):
        moves = sampled_moves(rng, STEPS)
        arrays[f"moves_{e}"] = moves
        for kind in KINDS:
            for k, v in record(kind, SEED + e, moves).items():
                arrays[f"{kind}_{e}_{k}"] = v
    np.savez_compressed(args.out, **arrays)
    print(f"wrote {args.out} ({args.out.stat().st_size // 1024} KiB)")


if __name__ == "__main__":
    main()
