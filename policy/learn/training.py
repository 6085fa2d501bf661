"""PPO training of the GATv2 explorer in the grid world: ``train(TrainConfig(...))``.

Writes into ``out``: ``policy.pt`` (plain state-dict tensors) and ``policy.json`` (metadata,
``policy.model.checkpoints``), ``progress.csv``, ``ppo.csv``, ``tb/`` and
``training_curve.png`` (``policy.learn.logs``), ``resume.pt`` (``policy.learn.resume``),
``eval.csv`` and ``best.pt`` with ``eval_every`` (``policy.learn.held_out``), ``snapshots/``
with ``save_every`` or imitation. The command line is ``trailblaze train``
(``trailblaze.sim.cli.learning.train``, generated from ``TrainConfig``).
"""

from __future__ import annotations

import contextlib
import signal
import subprocess
import threading
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.callbacks import CallbackList

from trailblaze.console import logger
from trailblaze.policy.graph.builders import make_graph_builder
from trailblaze.policy.learn.config import ConfigError, TrainConfig
from trailblaze.policy.learn.held_out import HeldOutEval
from trailblaze.policy.learn.imitation import collect_demonstrations, imitate
from trailblaze.policy.learn.logs import TrainingLog, check_tensorboard, plot_curve, sb3_logger
from trailblaze.policy.learn.ppo import GraphActorCriticPolicy, GraphPPO
from trailblaze.policy.learn.resume import ResumeState, load_state, restore
from trailblaze.policy.learn.vec_env import env_config, make_vec_env
from trailblaze.policy.model.checkpoints import (
    CHECKPOINT_FORMAT,
    CheckpointError,
    load_checkpoint,
    save_checkpoint,
)
from trailblaze.policy.model.networks import PAPER_NET, NetConfig, trailblaze_net

log = logger(__name__)

def net_config_for(cfg: TrainConfig) -> NetConfig:
    """The network of an observation kind: the paper's, or our larger one."""
    if cfg.observation == "paper":
        return PAPER_NET
    builder = make_graph_builder(env_config(cfg))
    return trailblaze_net(builder.n_features, builder.edge_dim)


@contextlib.contextmanager
def stop_on_sigint(training_log: TrainingLog):
    """Ctrl-C asks the training to stop at its next env step (the callback returns False), so
    no file is cut mid-write; a second Ctrl-C raises KeyboardInterrupt at once."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)

    def handler(signum: int, frame: object) -> None:
        if training_log.stop_requested:
            raise KeyboardInterrupt
        training_log.stop_requested = True
        log.warning("stopping at the next step (Ctrl-C again to stop at once)")

    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              check=True, cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def resolve_device(config: TrainConfig) -> str:
    """``auto`` -> cuda when torch sees one, else cpu; ``ConfigError`` for cuda without one."""
    if config.device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if config.device == "cuda" and not torch.cuda.is_available():
        raise ConfigError("{device} cuda: torch sees no CUDA device here (torch "
                          f"{torch.__version__}); use --device cpu or auto", "device")
    return config.device


STALE = ("eval.csv", "best.pt", "best.json", "resume.pt", "resume.json")
"""Outputs a new run (not ``resume``) in an existing ``out`` removes, with ``tb/``'s event
files: they would otherwise mix an older run's figures into this one's."""


def clear_outputs(out: Path) -> None:
    """Remove an older run's ``STALE`` outputs and TensorBoard events from ``out``."""
    for name in STALE:
        (out / name).unlink(missing_ok=True)
    for events in (out / "tb").glob("events.out.tfevents.*"):
        events.unlink()


def _model(config: TrainConfig, venv, net: NetConfig, device: str = "cpu",
           seed: int | None = None) -> GraphPPO:
    return GraphPPO(
        GraphActorCriticPolicy, venv,
        learning_rate=config.learning_rate, n_steps=config.n_steps,
        batch_size=config.batch_size, n_epochs=config.n_epochs, gamma=config.gamma,
        gae_lambda=config.gae_lambda, clip_range=config.clip_range, ent_coef=config.ent_coef,
        vf_coef=config.vf_coef, max_grad_norm=config.max_grad_norm,
        critic_warmup=config.critic_warmup, policy_kwargs={"net_config": net.to_dict()},
        seed=config.seed if seed is None else seed, device=device, verbose=0,
    )


def init_checkpoint(config: TrainConfig) -> tuple[object, dict]:
    """The actor-critic and metadata of ``config.init_from``, checked before anything is
    written; ``ConfigError`` naming the field when it cannot start this run."""
    try:
        ac, meta = load_checkpoint(config.init_from)
    except CheckpointError as err:
        raise ConfigError("{init_from}: {why}", "init_from", why=err) from None
    if meta.get("observation") != config.observation:
        raise ConfigError("{init_from} was trained with observation {got!r}, this run uses "
                          "{want!r} (set --observation)", "init_from",
                          got=meta.get("observation"), want=config.observation)
    return ac, meta


def start_from(model, config: TrainConfig, init: tuple[object, dict]) -> None:
    """Load the checked ``init_from`` actor-critic into the PPO model."""
    ac, meta = init
    try:
        model.policy.ac.load_state_dict(ac.state_dict())  # type: ignore[attr-defined]
    except RuntimeError as err:
        raise ConfigError("{init_from}: its network does not fit this run's ({why})",
                          "init_from", why=str(err).splitlines()[0]) from None
    log.info("starting from %s (%s)", config.init_from, meta.get("train", {}).get(
        "method", f"{meta.get('timesteps', '?')} steps"))


def train(config: TrainConfig) -> Path:
    """Train (or with ``resume`` continue), then write checkpoint, metadata, logs and curve
    into ``config.out``."""
    config.validate()
    out = Path(config.out)
    state = load_state(config) if config.resume else None
    init = init_checkpoint(config) if config.init_from and not state else None
    device = resolve_device(config)
    if config.tensorboard:
        check_tensorboard()  # before anything is written
    out.mkdir(parents=True, exist_ok=True)
    if not state:
        clear_outputs(out)
    logger_ = sb3_logger(out, config.tensorboard, append=state is not None)
    torch.set_num_threads(config.threads)
    t0 = time.perf_counter()
    updates = state["updates_done"] if state else 0
    venv = make_vec_env(config, config.train_seeds(updates))
    net = net_config_for(config)
    model = _model(config, venv, net, device, config.seed + updates)
    model.set_logger(logger_)
    bc_losses: list[float] = list(state.get("imitation_losses", [])) if state else []
    if state:
        restore(model, state)
        log.info("resuming at step %d of %d (%d updates done)", model.num_timesteps,
                 config.timesteps, updates)
    elif init is not None:
        start_from(model, config, init)
    if not state and config.imitation_steps:
        obs, acts = collect_demonstrations(config, config.imitation_steps)
        rng = np.random.default_rng(config.seed)
        bc_losses = imitate(model.policy, obs, acts, config.imitation_epochs, 256, 1e-3, rng)
        log.info("imitation: %d demonstrations cloned, loss %s", len(acts),
                 " -> ".join(f"{x:.3f}" for x in bc_losses))
    t_ppo = time.perf_counter()
    start_steps = model.num_timesteps
    k = env_config(config).k
    snap_meta = {"format": CHECKPOINT_FORMAT, "reward": config.reward,
                 "observation": config.observation, "seed": config.seed, "net": net.to_dict(),
                 "max_frontiers": config.max_frontiers, "k": k}
    if config.imitation_steps and not state:
        save_checkpoint(model.policy.ac, dict(snap_meta, timesteps=0),
                        out / "snapshots" / "step_0.pt")
    training_log = TrainingLog(out / "progress.csv", config.timesteps, config.progress,
                               config.max_minutes * 60.0,
                               (config.save_every, snap_meta) if config.save_every else None,
                               append=state is not None)
    resume_state = ResumeState(config, {"imitation_losses": bc_losses})
    callbacks = [training_log, resume_state]
    if config.eval_every:
        best = tuple(state["best"]) if state and state.get("best") else None
        held_out = HeldOutEval(config, snap_meta, best, shared=resume_state.extra)
        callbacks.append(held_out)
    interrupted = False
    if model.num_timesteps < config.timesteps:
        try:
            # On cuda the networks' own factory calls (zeros, full, ...) must land there too;
            # on cpu no device mode (it would intercept every torch call).
            place = torch.device(device) if device != "cpu" else contextlib.nullcontext()
            with place, stop_on_sigint(training_log):
                model.learn(total_timesteps=config.timesteps - model.num_timesteps,
                            callback=CallbackList(callbacks), reset_num_timesteps=False,
                            progress_bar=False)
        except KeyboardInterrupt:
            training_log.stop_requested = True
            training_log._on_training_end()
        interrupted = training_log.stop_requested
        if interrupted:
            log.info("interrupted at step %d: continue with --resume (from the last update, "
                     "step %d)", model.num_timesteps, resume_state.saved_at)
    if not interrupted and model.num_timesteps >= config.timesteps:
        resume_state.save()  # a finished run can still be extended: --resume --timesteps more
    logger_.close()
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
        "ppo_steps_per_s": round((model.num_timesteps - start_steps) / max(ppo_wall, 1e-9), 1),
        "rollout_s": round(training_log.rollout_s, 3),
        "update_s": round(max(ppo_wall - training_log.rollout_s, 0.0), 3),
        "threads": config.threads,
        "device": device,
        "literal_potential": config.literal_potential,
        "resumed_from": start_steps if state else None,
        "interrupted": interrupted,
        "net": net.to_dict(),
        "max_frontiers": config.max_frontiers,
        "k": k,
        "train": {k: (str(v) if isinstance(v, Path) else v) for k, v in asdict(config).items()},
        "imitation_losses": [round(x, 4) for x in bc_losses],
        "episodes": len(training_log.rows),
    }
    save_checkpoint(model.policy.ac, meta, out / "policy.pt")
    plot_curve(out / "progress.csv", out / "training_curve.png")
    if model.num_timesteps < config.timesteps and not interrupted:
        log.info("stopped at %d of %d steps (max_minutes %.1f)", model.num_timesteps,
                 config.timesteps, config.max_minutes)
    return out / "policy.pt"
