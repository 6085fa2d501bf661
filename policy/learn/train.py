"""Compatibility face of the training package, split by concept (import from those modules):

``config`` (``TrainConfig``), ``training`` (``train``, the PPO loop), ``checkpoints``
(save / load, ``CheckpointError``), ``imitation`` (demonstrations, behaviour cloning),
``vec_env`` (training environments), ``logs`` (CSV, bar, snapshots, curve). The command line
is ``trailblaze train`` (``trailblaze.sim.commands.train``).
"""

from __future__ import annotations

from trailblaze.policy.learn.checkpoints import CheckpointError, load_checkpoint, save_checkpoint
from trailblaze.policy.learn.config import ConfigError, TrainConfig
from trailblaze.policy.learn.imitation import collect_demonstrations
from trailblaze.policy.learn.logs import plot_curve
from trailblaze.policy.learn.training import net_config_for, train

__all__ = ["CheckpointError", "ConfigError", "TrainConfig", "collect_demonstrations",
           "load_checkpoint", "net_config_for", "plot_curve", "save_checkpoint", "train"]
