"""PPO training of the GATv2 explorer in the grid world: ``train(TrainConfig(...))``.

Writes into ``out``: ``policy.pt`` (plain state-dict tensors) and ``policy.json`` (metadata,
``policy.learn.checkpoints``), ``progress.csv`` and ``training_curve.png``
(``policy.learn.logs``), ``snapshots/`` with ``save_every`` or imitation. The command line
is ``trailblaze train`` (``trailblaze.sim.commands.train``, generated from ``TrainConfig``).
"""

from __future__ import annotations

import subprocess
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch

from trailblaze.console import logger
from trailblaze.policy.graph.builders import make_graph_builder
from trailblaze.policy.learn.checkpoints import CHECKPOINT_FORMAT, save_checkpoint
from trailblaze.policy.learn.config import TrainConfig
from trailblaze.policy.learn.imitation import collect_demonstrations, imitate
from trailblaze.policy.learn.logs import TrainingLog, plot_curve
from trailblaze.policy.learn.networks import PAPER_NET, NetConfig, trailblaze_net
from trailblaze.policy.learn.ppo import GraphActorCriticPolicy, GraphPPO
from trailblaze.policy.learn.vec_env import env_config, make_vec_env

log = logger(__name__)

def net_config_for(cfg: TrainConfig) -> NetConfig:
    """The network of an observation kind: the paper's, or our larger one."""
    if cfg.observation == "paper":
        return PAPER_NET
    builder = make_graph_builder(env_config(cfg))
    return trailblaze_net(builder.n_features, builder.edge_dim)


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              check=True, cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _model(config: TrainConfig, venv, net: NetConfig) -> GraphPPO:
    return GraphPPO(
        GraphActorCriticPolicy, venv,
        learning_rate=config.learning_rate, n_steps=config.n_steps,
        batch_size=config.batch_size, n_epochs=config.n_epochs, gamma=config.gamma,
        gae_lambda=config.gae_lambda, clip_range=config.clip_range, ent_coef=config.ent_coef,
        vf_coef=config.vf_coef, max_grad_norm=config.max_grad_norm,
        critic_warmup=config.critic_warmup, policy_kwargs={"net_config": net.to_dict()},
        seed=config.seed, device="cpu", verbose=0,
    )


def train(config: TrainConfig) -> Path:
    """Train, then write checkpoint, metadata, CSV log and curve into ``config.out``."""
    config.validate()
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(config.threads)
    t0 = time.perf_counter()
    venv = make_vec_env(config)
    net = net_config_for(config)
    model = _model(config, venv, net)
    bc_losses: list[float] = []
    if config.imitation_steps:
        obs, acts = collect_demonstrations(config, config.imitation_steps)
        rng = np.random.default_rng(config.seed)
        bc_losses = imitate(model.policy, obs, acts, config.imitation_epochs, 256, 1e-3, rng)
        log.info("imitation: %d demonstrations cloned, loss %s", len(acts),
                 " -> ".join(f"{x:.3f}" for x in bc_losses))
    t_ppo = time.perf_counter()
    k = env_config(config).k
    snap_meta = {"format": CHECKPOINT_FORMAT, "reward": config.reward,
                 "observation": config.observation, "seed": config.seed, "net": net.to_dict(),
                 "max_frontiers": config.max_frontiers, "k": k}
    if config.imitation_steps:
        save_checkpoint(model.policy.ac, dict(snap_meta, timesteps=0),
                        out / "snapshots" / "step_0.pt")
    training_log = TrainingLog(out / "progress.csv", config.timesteps, config.progress,
                               config.max_minutes * 60.0,
                               (config.save_every, snap_meta) if config.save_every else None)
    model.learn(total_timesteps=config.timesteps, callback=training_log)
    venv.close()
    wall = time.perf_counter() - t0
    ppo_wall = time.perf_counter() - t_ppo
    meta = {
        "format": CHECKPOINT_FORMAT,
        "reward": config.reward,
        "observation": config.observation,
        "timesteps": int(model.num_timesteps),
        "timesteps_requested": config.timesteps,
        "seed": config.seed,
        "git_commit": _git_commit(),
        "wall_time_s": round(wall, 1),
        "ppo_steps_per_s": round(model.num_timesteps / max(ppo_wall, 1e-9), 1),
        "rollout_s": round(training_log.rollout_s, 3),
        "update_s": round(max(ppo_wall - training_log.rollout_s, 0.0), 3),
        "threads": config.threads,
        "net": net.to_dict(),
        "max_frontiers": config.max_frontiers,
        "k": k,
        "train": {k: (str(v) if isinstance(v, Path) else v) for k, v in asdict(config).items()},
        "imitation_losses": [round(x, 4) for x in bc_losses],
        "episodes": len(training_log.rows),
    }
    save_checkpoint(model.policy.ac, meta, out / "policy.pt")
    plot_curve(out / "progress.csv", out / "training_curve.png")
    if model.num_timesteps < config.timesteps:
        log.info("stopped at %d of %d steps (max_minutes %.1f)", model.num_timesteps,
                 config.timesteps, config.max_minutes)
    return out / "policy.pt"
