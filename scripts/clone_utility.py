"""Clone a classical planner (utility or tour) into a ``trailblaze-v2`` GATv2 policy by DAgger.

Trains on demonstration worlds only (seeds ``seed + 1,000,003 + episode``); optional quick
evaluation on the tuning worlds 0-19 (never on the held-out 777000-777099). Writes
``OUT/policy.pt`` + ``policy.json`` (the checkpoint contract: plain tensors + JSON).

Examples:
  python -m scripts.clone_utility --out runs/clone-u1 --rounds 8000,4000,4000 --epochs 6,3,3
  python -m scripts.clone_utility --out runs/clone-u1 --eval-only --worlds 20
  python -m scripts.clone_utility --teacher tour --out runs/clone-t0 --seed 0
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from scripts.quick_eval import evaluate
from trailblaze.console import logger
from trailblaze.policy.explorers.registry import make_explorer
from trailblaze.policy.learn.config import TrainConfig
from trailblaze.policy.learn.dagger import dagger
from trailblaze.policy.learn.training import _git_commit, _model, net_config_for
from trailblaze.policy.learn.vec_env import make_vec_env
from trailblaze.policy.model.checkpoints import CHECKPOINT_FORMAT, save_checkpoint

log = logger(__name__)

TEACHERS = {"utility": "utility (lambda 0.15)",
            "tour": "tour (tiles of 9, prize 0.3, replan 8, max_nodes 16)"}


def _ints(text: str) -> list[int]:
    return [int(v) for v in text.split(",")]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0], epilog=__doc__.split(
        "Examples:")[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--teacher", choices=("utility", "tour"), default="utility",
                   help="the classical planner that labels every state (its tuned defaults)")
    p.add_argument("--rounds", type=_ints, default=[8000, 4000, 4000],
                   help="labelled states per DAgger round (round 0: teacher rollouts)")
    p.add_argument("--epochs", type=_ints, default=[6, 3, 3], help="cloning epochs per round")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--worlds", type=int, default=0, help="quick evaluation on tuning worlds")
    p.add_argument("--eval-only", action="store_true")
    a = p.parse_args()
    if len(a.rounds) != len(a.epochs):
        p.error("--rounds and --epochs need as many entries")
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    ckpt = a.out / "policy.pt"
    if not a.eval_only:
        cfg = TrainConfig(observation="trailblaze-v2", seed=a.seed, n_envs=1, n_steps=64,
                          mini_batches=1, out=a.out)
        venv = make_vec_env(cfg)
        net = net_config_for(cfg)
        model = _model(cfg, venv, net)
        t0 = time.perf_counter()
        rng = np.random.default_rng(a.seed)
        losses = dagger(model.policy, cfg, make_explorer(a.teacher), a.rounds, a.epochs, rng)
        meta = {"format": CHECKPOINT_FORMAT, "reward": cfg.reward,
                "observation": cfg.observation, "timesteps": 0, "seed": a.seed,
                "git_commit": _git_commit(), "wall_time_s": round(time.perf_counter() - t0, 1),
                "net": net.to_dict(), "max_frontiers": cfg.max_frontiers, "k": 3,
                "train": {"method": "dagger", "teacher": TEACHERS[a.teacher],
                          "rounds": a.rounds, "epochs": a.epochs},
                "imitation_losses": [[round(x, 4) for x in r] for r in losses]}
        save_checkpoint(model.policy.ac, meta, ckpt)
        log.info("saved %s", ckpt)
    if a.worlds:
        for greedy in (False, True):
            res = evaluate(str(ckpt), list(range(a.worlds)), 1000, greedy=greedy)
            print(json.dumps(res))


if __name__ == "__main__":
    main()
