"""Behaviour cloning before PPO: nearest-frontier demonstrations, cloned by the actor.

Used by our ``sga`` setup (``imitation_steps`` > 0); the paper's runs skip it.
"""

from __future__ import annotations

import numpy as np
import torch

from trailblaze.policy.explorers.classical import FrontierExplorer
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.learn.config import TrainConfig
from trailblaze.policy.learn.ppo import GraphActorCriticPolicy
from trailblaze.policy.learn.vec_env import env_config
from trailblaze.policy.model.networks import move_mask, to_batch

DEMO_SEED_OFFSET = 1_000_003
"""Demonstration worlds are seeded ``seed + DEMO_SEED_OFFSET + episode``: apart from PPO's."""


def collect_demonstrations(cfg: TrainConfig, steps: int) -> tuple[dict, np.ndarray]:
    """Nearest-frontier rollouts: (padded observations, teacher moves) on seeds apart.

    Only moves the actor could take (``move_mask``) are kept as demonstrations."""
    env = GridExploreEnv(env_config(cfg))
    teacher = FrontierExplorer()
    keys = list(env.observation_space.spaces)
    obs_buf: dict[str, list] = {k: [] for k in keys}
    acts: list[int] = []
    episode = 0
    obs, _ = env.reset(seed=cfg.seed + DEMO_SEED_OFFSET)
    while len(acts) < steps:
        a = teacher.act(env.view())
        ok = move_mask(torch.as_tensor(obs["action_mask"][None] > 0.5))[0, a]
        if bool(ok):
            for k in keys:
                obs_buf[k].append(obs[k])
            acts.append(a)
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            episode += 1
            obs, _ = env.reset(seed=cfg.seed + DEMO_SEED_OFFSET + episode)
    return {k: np.stack(v) for k, v in obs_buf.items()}, np.asarray(acts, dtype=np.int64)


def imitate(policy: GraphActorCriticPolicy, obs: dict[str, np.ndarray], actions: np.ndarray,
            epochs: int, batch_size: int, lr: float, rng: np.random.Generator) -> list[float]:
    """Behaviour cloning of the actor on (obs, teacher action) pairs; returns epoch losses."""
    params = list(policy.ac.policy.parameters())
    opt = torch.optim.Adam(params, lr=lr)
    n = len(actions)
    tensors = {k: torch.as_tensor(v) for k, v in obs.items()}
    act = torch.as_tensor(actions, dtype=torch.long)
    losses = []
    for _ in range(epochs):
        order = torch.as_tensor(rng.permutation(n))
        total = 0.0
        for start in range(0, n, batch_size):
            idx = order[start : start + batch_size]
            logits, _ = policy.ac.policy(to_batch({k: v[idx] for k, v in tensors.items()}))
            loss = torch.nn.functional.cross_entropy(logits, act[idx])
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(params, 0.5)
            opt.step()
            total += float(loss.detach()) * len(idx)
        losses.append(total / n)
    return losses
