"""``trailblaze train``: PPO training of the GATv2 explorer in the grid world."""

from __future__ import annotations

import argparse

HELP = """Train the GATv2 exploration policy with PPO (stable-baselines3) in the grid world.

Rewards: sge sgd sgpe sga fe fd fpe fa (the paper's eight). Observations: `paper` (the
paper's graph and networks, faithfully; the default) or `trailblaze` (ours, the shipped
`sga`). Defaults are the paper's Table "Parameters" (rollout 1024 per env, 8 epochs,
64 mini-batches per epoch, lr 3e-4, 4e5 steps). Writes OUT/policy.pt (plain tensors),
OUT/policy.json (metadata: reward, observation, steps, seed, git commit, wall time,
throughput), OUT/progress.csv (one row per episode) and OUT/training_curve.png.
Load the result anywhere an explorer is asked for: --explorer OUT/policy.pt.

examples:
  trailblaze train --reward sga --out runs/train/sga-paper
  trailblaze train --reward sga --observation trailblaze --imitation-steps 20000 \\
      --critic-warmup 2 --n-steps 512 --mini-batches 8 --epochs 4 --out runs/train/sga
  trailblaze train --reward fe --timesteps 20000 --out runs/train/fe-smoke
  trailblaze train --reward sga --n-envs 16 --threads 2 --out runs/train/fast
      (16 envs: mini-batches of 256 graphs, the fastest setup here; see docs/TRAINING.md)
"""


def add_parser(sub, full: bool = True) -> argparse.ArgumentParser:
    """The ``train`` parser. Its options come from ``policy.learn.train``, which imports torch and
    stable-baselines3 (seconds); the CLI asks for them (``full``) only when ``train`` is the
    command being run, so every other command starts fast."""
    p = sub.add_parser("train", help="PPO training of the GNN explorer", description=HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    if full:
        from trailblaze.policy.learn import train

        train.add_arguments(p)
    return p


def run(args: argparse.Namespace) -> int:
    from trailblaze.policy.learn import train

    return int(train.main(args) or 0)
