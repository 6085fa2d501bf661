"""DAgger from a classical teacher: the learner drives, the teacher labels every state."""

from __future__ import annotations

import numpy as np
import torch

from trailblaze.console import logger, progress
from trailblaze.policy.explorers.base import Explorer
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.learn.config import TrainConfig
from trailblaze.policy.learn.imitation import DEMO_SEED_OFFSET, imitate
from trailblaze.policy.learn.ppo import GraphActorCriticPolicy
from trailblaze.policy.learn.vec_env import env_config
from trailblaze.policy.model.networks import PolicyNet, move_mask, to_batch

log = logger(__name__)


def learner_move(net: PolicyNet, obs: dict[str, np.ndarray], rng: np.random.Generator,
                 greedy: bool) -> int:
    """The learner's move on one padded observation (sampled with ``rng`` unless greedy)."""
    with torch.no_grad():
        logits, _ = net(to_batch({k: torch.as_tensor(v[None]) for k, v in obs.items()}))
    p = torch.softmax(logits[0].double(), 0).numpy()
    if greedy:
        return int(np.argmax(p))
    return int(rng.choice(len(p), p=p / p.sum()))


def collect(cfg: TrainConfig, teacher: Explorer, steps: int, first_episode: int,
            learner: PolicyNet | None, rng: np.random.Generator,
            greedy: bool = False) -> tuple[dict, np.ndarray, int]:
    """``steps`` labelled states: (padded observations, teacher moves, episodes used).

    The moves taken are the teacher's (``learner`` None) or the learner's; the label is always
    the teacher's. Worlds are seeded ``cfg.seed + DEMO_SEED_OFFSET + first_episode + i`` (apart
    from PPO's). Only labels the actor could take (``move_mask``) are kept."""
    env = GridExploreEnv(env_config(cfg))
    keys = list(env.observation_space.spaces)
    obs_buf: dict[str, list] = {k: [] for k in keys}
    acts: list[int] = []
    episode = first_episode
    obs, _ = env.reset(seed=cfg.seed + DEMO_SEED_OFFSET + episode)
    teacher.reset(rng)
    with progress(total=steps, desc="dagger") as bar:
        while len(acts) < steps:
            a = teacher.act(env.view())
            if bool(move_mask(torch.as_tensor(obs["action_mask"][None] > 0.5))[0, a]):
                for k in keys:
                    obs_buf[k].append(obs[k])
                acts.append(a)
                bar.update(1)
            move = a if learner is None else learner_move(learner, obs, rng, greedy)
            obs, _, term, trunc, _ = env.step(move)
            if term or trunc:
                episode += 1
                obs, _ = env.reset(seed=cfg.seed + DEMO_SEED_OFFSET + episode)
                teacher.reset(rng)  # a planner with a plan (tour) starts each world afresh
    stacked = {k: np.stack(v) for k, v in obs_buf.items()}
    return stacked, np.asarray(acts, dtype=np.int64), episode + 1 - first_episode


def dagger(policy: GraphActorCriticPolicy, cfg: TrainConfig, teacher: Explorer,
           rounds: list[int], epochs: list[int], rng: np.random.Generator,
           lr: float = 1e-3) -> list[list[float]]:
    """Round 0: teacher rollouts; round i > 0: learner rollouts (sampled) labelled by the
    teacher; after each round the actor is cloned on everything so far. Returns the losses."""
    data: list[tuple[dict, np.ndarray]] = []
    episode = 0
    losses = []
    for i, (steps, ep) in enumerate(zip(rounds, epochs, strict=True)):
        learner = None if i == 0 else policy.ac.policy
        obs, acts, used = collect(cfg, teacher, steps, episode, learner, rng)
        episode += used
        data.append((obs, acts))
        all_obs = {k: np.concatenate([d[0][k] for d in data]) for k in obs}
        all_acts = np.concatenate([d[1] for d in data])
        losses.append(imitate(policy, all_obs, all_acts, ep, 256, lr, rng))
        log.info("dagger round %d: %d labels (%d episodes), loss %s", i, len(all_acts), used,
                 " -> ".join(f"{x:.3f}" for x in losses[-1]))
    return losses
