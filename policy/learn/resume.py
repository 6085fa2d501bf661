"""Resume state of a training run (``out/resume.pt``): what ``--resume`` continues from."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

from trailblaze.policy.learn.config import ConfigError, TrainConfig

RESUME_FILE = "resume.pt"
"""Parameters, optimizer state, counters and the reward normaliser (plain tensors and numbers,
loaded weights-only); ``resume.json`` beside it holds the settings of the run."""

MAY_CHANGE = ("timesteps", "resume", "max_minutes", "save_every", "progress", "threads",
              "device", "tensorboard", "eval_every", "eval_episodes", "eval_seed", "eval_steps",
              "eval_greedy", "extra", "vec_env", "out")
"""Settings a resumed run may set anew; any other must equal the stopped run's."""


def _settings(config: TrainConfig) -> dict:
    return {k: (str(v) if isinstance(v, Path) else v) for k, v in asdict(config).items()}


def save_state(model, config: TrainConfig, path: Path, extra: dict) -> None:
    """``path`` and ``path.with_suffix('.json')`` (written to a temporary name, then moved, so
    a kill mid-write leaves the previous state)."""
    venv = model.get_env()
    state = {
        "policy": {k: v.detach().cpu().clone() for k, v in model.policy.state_dict().items()},
        "optimizer": model.policy.optimizer.state_dict(),
        "num_timesteps": int(model.num_timesteps),
        "n_updates": int(model._n_updates),
        "updates_done": int(model._updates_done),
        **extra,
    }
    if isinstance(venv, VecNormalize):
        rms = venv.ret_rms
        state["ret_rms"] = {"mean": torch.as_tensor(np.asarray(rms.mean, dtype=np.float64)),
                            "var": torch.as_tensor(np.asarray(rms.var, dtype=np.float64)),
                            "count": float(rms.count)}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    torch.save(state, tmp)
    meta = {"num_timesteps": state["num_timesteps"], "settings": _settings(config)}
    path.with_suffix(".json.tmp").write_text(json.dumps(meta, indent=2) + "\n")
    tmp.replace(path)
    path.with_suffix(".json.tmp").replace(path.with_suffix(".json"))


def load_state(config: TrainConfig) -> dict:
    """The resume state in ``config.out``; ``ConfigError`` (one line) when there is none or
    the settings differ from the stopped run's."""
    path = Path(config.out) / RESUME_FILE
    meta_path = path.with_suffix(".json")
    if not path.is_file() or not meta_path.is_file():
        raise ConfigError("{resume}: no resume state in {out} (expected {file}, written after "
                          "every PPO update)", "resume", "out", file=path)
    saved = json.loads(meta_path.read_text())["settings"]
    now = _settings(config)
    for key, value in saved.items():
        if key not in MAY_CHANGE and now.get(key) != value:
            raise ConfigError("{resume}: {key} is {now!r} but the stopped run in {out} used "
                              "{was!r}", "resume", "out", key=key, now=now.get(key), was=value)
    return torch.load(path, map_location="cpu", weights_only=True)


def restore(model, state: dict) -> None:
    """Parameters, optimizer, counters and normaliser back into a freshly built model."""
    model.policy.load_state_dict(state["policy"])
    model.policy.optimizer.load_state_dict(state["optimizer"])
    model.num_timesteps = state["num_timesteps"]
    model._n_updates = state["n_updates"]
    model._updates_done = state["updates_done"]
    venv = model.get_env()
    if "ret_rms" in state and isinstance(venv, VecNormalize):
        venv.ret_rms.mean = state["ret_rms"]["mean"].numpy()
        venv.ret_rms.var = state["ret_rms"]["var"].numpy()
        venv.ret_rms.count = state["ret_rms"]["count"]


class ResumeState(BaseCallback):
    """Writes the resume state after every PPO update (at the next rollout's start), so a
    stop at any moment loses at most the rollout in progress."""

    def __init__(self, config: TrainConfig, extra: dict) -> None:
        super().__init__()
        self.config = config
        self.extra = extra
        self.path = Path(config.out) / RESUME_FILE
        self.saved_at = -1

    def _on_training_start(self) -> None:
        self.saved_at = self.model.num_timesteps  # nothing new yet (a resume starts here)

    def _on_rollout_start(self) -> None:
        if self.model.num_timesteps != self.saved_at:
            self.save()

    def save(self) -> None:
        """Write the state now (also called at the end of a finished run)."""
        save_state(self.model, self.config, self.path, self.extra)
        self.saved_at = self.model.num_timesteps

    def _on_step(self) -> bool:
        return True
