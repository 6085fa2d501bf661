"""Evaluation on held-out worlds during training: median steps to 95 % and coverage, best.pt."""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback

from trailblaze.console import logger
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.learn.config import TrainConfig
from trailblaze.policy.learn.vec_env import env_config
from trailblaze.policy.model.checkpoints import save_checkpoint
from trailblaze.policy.model.networks import ActorCritic, to_batch

log = logger(__name__)

THRESHOLD = 0.95
"""Coverage whose first step is reported (the paper's Fig. sim figure)."""
EVAL_COLUMNS = ("timestep", "median_steps_to_95", "never_95", "median_coverage",
                "mean_reward", "best")
"""Columns of ``out/eval.csv``; a world that never reaches 95 % counts as ``eval_steps``."""


def evaluate_held_out(ac: ActorCritic, config: TrainConfig, rng: np.random.Generator | None = None
             ) -> dict[str, float]:
    """``eval_episodes`` episodes on worlds ``eval_seed + i`` (the same ones every time): the
    median first step at >= 95 % coverage, the median coverage at the end, the mean reward."""
    env = GridExploreEnv(replace(env_config(config), max_steps=config.eval_steps))
    device = next(ac.parameters()).device
    steps, cover, rewards = [], [], []
    was_training = ac.training
    ac.eval()
    for i in range(config.eval_episodes):
        obs, _ = env.reset(seed=config.eval_seed + i)
        first, total, done = float(config.eval_steps), 0.0, False
        while not done:
            batch = {k: torch.as_tensor(v[None], device=device) for k, v in obs.items()}
            with torch.no_grad():
                logits, _ = ac.policy(to_batch(batch))
            p = torch.softmax(logits[0].double(), 0).cpu().numpy()
            action = int(np.argmax(p)) if rng is None else int(rng.choice(len(p), p=p / p.sum()))
            obs, r, terminated, truncated, info = env.step(action)
            total += r
            done = terminated or truncated
            if info["coverage"] >= THRESHOLD and first == config.eval_steps:
                first = float(info["steps"])
        steps.append(first)
        cover.append(env.coverage)
        rewards.append(total)
    ac.train(was_training)
    return {"median_steps_to_95": float(np.median(steps)),
            "never_95": int(sum(s >= config.eval_steps for s in steps)),
            "median_coverage": float(np.median(cover)), "mean_reward": float(np.mean(rewards))}


class HeldOutEval(BaseCallback):
    """Every ``eval_every`` steps: ``evaluate``, record ``eval/*`` in SB3's logger (CSV and
    TensorBoard), append a row to ``out/eval.csv``, keep the best parameters in ``out/best.pt``
    (fewest median steps to 95 %, then highest median coverage)."""

    def __init__(self, config: TrainConfig, meta: dict, best: tuple[float, float] | None = None,
                 shared: dict | None = None) -> None:
        super().__init__()
        self.shared = shared if shared is not None else {}
        """Gets ``best`` (the resume state carries it, so a resumed run keeps the bar)."""
        self.config = config
        self.meta = meta
        self.out = Path(config.out)
        self.best = best
        """(median steps to 95 %, -median coverage) of best.pt; smaller is better."""
        self.next_eval = 0
        self.rng = None if config.eval_greedy else np.random.default_rng(config.eval_seed)

    def _on_training_start(self) -> None:
        every = self.config.eval_every
        self.next_eval = (self.model.num_timesteps // every + 1) * every

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next_eval:
            self.run()
            self.next_eval += self.config.eval_every
        return True

    def run(self) -> dict[str, float]:
        """Evaluate now; log, and save best.pt when it is the best so far."""
        res = evaluate_held_out(self.model.policy.ac, self.config, self.rng)
        key = (res["median_steps_to_95"], -res["median_coverage"])
        better = self.best is None or key < self.best
        if better:
            self.best = key
            self.shared["best"] = list(key)
            save_checkpoint(self.model.policy.ac, dict(self.meta, timesteps=self.num_timesteps,
                                                       eval=res), self.out / "best.pt")
        for k, v in res.items():
            self.logger.record(f"eval/{k}", v)
        path = self.out / "eval.csv"
        new = not path.exists()
        with open(path, "a", newline="") as fh:
            writer = csv.DictWriter(fh, list(EVAL_COLUMNS))
            if new:
                writer.writeheader()
            writer.writerow({"timestep": self.num_timesteps, **{k: round(v, 4)
                             for k, v in res.items()}, "best": int(better)})
        log.info("eval at %d steps: median steps to 95 %% %.0f (%d never), coverage %.3f%s",
                 self.num_timesteps, res["median_steps_to_95"], res["never_95"],
                 res["median_coverage"], " (best)" if better else "")
        return res
