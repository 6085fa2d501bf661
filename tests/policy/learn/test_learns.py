"""A short PPO training on a small world learns: the trained policy explores clearly more than
the same network untrained and than uniformly random moves (fixed seeds; real PPO, env, nets)."""

from __future__ import annotations

import time

import numpy as np
import torch
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
from trailblaze.policy.learn.config import TrainConfig
from trailblaze.policy.learn.training import _model, net_config_for
from trailblaze.policy.mapping.worlds import WorldConfig
from trailblaze.policy.model.networks import ActorCritic, to_batch

SMALL = GridEnvConfig(world=WorldConfig(rows=12, cols=12, circles=4), lidar_range=2.0,
                      max_steps=60, observation="trailblaze", reward="sga", max_frontiers=32)
"""12 x 12 cells, 4 circles, a 2 m LiDAR (so moves matter), 60-step episodes."""
CONFIG = TrainConfig(observation="trailblaze", n_envs=4, n_steps=64, mini_batches=4, n_epochs=4,
                     learning_rate=3e-3, timesteps=1024, max_frontiers=32, seed=0,
                     progress=False)
WORLDS, HORIZON = 12, 30
"""Evaluation: coverage after 30 moves on 12 worlds of seeds 10,000.. (training: 0..3)."""


def _coverage(act) -> float:
    env = GridExploreEnv(SMALL)
    cover = []
    for i in range(WORLDS):
        obs, _ = env.reset(seed=10_000 + i)
        for _ in range(HORIZON):
            obs, _, terminated, truncated, _ = env.step(act(obs))
            if terminated or truncated:
                break
        cover.append(env.coverage)
    return float(np.mean(cover))


def _sampled(ac: ActorCritic, seed: int):
    rng = np.random.default_rng(seed)

    def act(obs: dict) -> int:
        with torch.no_grad():
            logits, _ = ac.policy(to_batch({k: torch.as_tensor(v[None]) for k, v in obs.items()}))
        p = torch.softmax(logits[0].double(), 0).numpy()
        return int(rng.choice(len(p), p=p / p.sum()))

    return act


def test_short_training_beats_random_and_untrained_by_a_clear_margin() -> None:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        venv = DummyVecEnv([lambda: Monitor(GridExploreEnv(SMALL))] * CONFIG.n_envs)
        venv.seed(CONFIG.seed)
        model = _model(CONFIG, VecNormalize(venv, norm_obs=False, norm_reward=True),
                       net_config_for(CONFIG))
        rng = np.random.default_rng(0)
        random_moves = _coverage(lambda obs: int(rng.integers(9)))
        untrained = _coverage(_sampled(model.policy.ac, 1))
        t0 = time.perf_counter()
        model.learn(CONFIG.timesteps)
        seconds = time.perf_counter() - t0
        trained = _coverage(_sampled(model.policy.ac, 1))
    finally:
        torch.set_num_threads(threads)
    figures = (f"coverage after {HORIZON} moves: random {random_moves:.3f}, untrained "
               f"{untrained:.3f}, trained {trained:.3f} ({CONFIG.timesteps} steps, "
               f"{seconds:.0f} s)")
    print(figures)
    assert trained >= random_moves + 0.1, figures
    assert trained >= untrained + 0.1, figures
