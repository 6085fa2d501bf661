"""``trailblaze train``: PPO training of the GATv2 explorer in the grid world."""

from __future__ import annotations

import argparse

HELP = """Train the GATv2 exploration policy with PPO (stable-baselines3) in the grid world.

Rewards: sge sgd sgpe sga fe fd fpe fa (the paper's eight). Observations: `trailblaze`
(ours, the default for the shipped `sga`) or `paper` (the paper's graph, faithfully).
Writes OUT/policy.pt (plain tensors), OUT/policy.json (metadata), a CSV log and a PNG
training curve.

examples:
  trailblaze train --reward sga --timesteps 400000 --out runs/train/sga
  trailblaze train --reward sga --observation paper --out runs/train/sga-paper
  trailblaze train --reward fe --timesteps 20000 --out runs/train/fe-smoke
"""


def add_parser(sub, full: bool = True) -> argparse.ArgumentParser:
    """The ``train`` parser. Its options come from ``policy.train``, which imports torch and
    stable-baselines3 (seconds); the CLI asks for them (``full``) only when ``train`` is the
    command being run, so every other command starts fast."""
    p = sub.add_parser("train", help="PPO training of the GNN explorer", description=HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    if full:
        from policy import train

        train.add_arguments(p)
    return p


def run(args: argparse.Namespace) -> int:
    from policy import train

    return int(train.main(args) or 0)
