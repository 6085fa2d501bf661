"""The training environments of a ``TrainConfig``: grid worlds in an SB3 vectorized env."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
from trailblaze.policy.learn.config import ConfigError, TrainConfig
from trailblaze.policy.mapping.worlds import World

WORLD_MAKERS: dict[str, Callable[[int], World]] = {}
"""Seed -> world makers of ``TrainConfig.worlds`` other than the forest, by ``worlds_key``;
``trailblaze train --worlds`` registers them (``sim/world/worldsets.py``'s makers)."""


def worlds_key(cfg: TrainConfig) -> str:
    """The ``WORLD_MAKERS`` key of ``cfg``'s worlds: indoor:ROWSxCOLS or the folder's path."""
    if cfg.worlds == "indoor":
        return f"indoor:{cfg.world_rows}x{cfg.world_cols}"
    return str(Path(cfg.worlds).resolve())


def world_maker(cfg: TrainConfig) -> Callable[[int], World] | None:
    """The maker of ``cfg``'s training worlds; None: the paper's forest."""
    if cfg.worlds == "forest":
        return None
    try:
        return WORLD_MAKERS[worlds_key(cfg)]
    except KeyError:
        raise ConfigError("{field} {got!r}: no world maker registered (trailblaze train "
                          "registers it; in Python: trailblaze.sim.cli.learning.train."
                          "register_worlds)", "worlds", got=cfg.worlds) from None


def env_config(cfg: TrainConfig) -> GridEnvConfig:
    """The grid world a training run explores (paper defaults besides reward / observation;
    ``worlds``: where each episode's world comes from)."""
    return GridEnvConfig(reward=cfg.reward, observation=cfg.observation,
                         max_frontiers=cfg.max_frontiers, target_coverage=cfg.target_coverage,
                         literal_potential=cfg.literal_potential, world_maker=world_maker(cfg))


def env_factory(cfg: TrainConfig) -> Callable[[], Monitor]:
    """A picklable-enough factory of one monitored env (SB3 logs episode reward / length)."""
    env_cfg = env_config(cfg)

    def make() -> Monitor:
        return Monitor(GridExploreEnv(env_cfg), info_keywords=("coverage", "interventions"))

    return make


def make_vec_env(cfg: TrainConfig, seed: int | None = None) -> VecEnv:
    """``n_envs`` worlds seeded ``seed + i`` (default ``cfg.seed``), rewards scaled when
    ``normalize_reward``."""
    fns = [env_factory(cfg) for _ in range(cfg.n_envs)]
    venv: VecEnv = SubprocVecEnv(fns) if cfg.vec_env == "subproc" else DummyVecEnv(fns)
    venv.seed(cfg.seed if seed is None else seed)
    if cfg.normalize_reward:
        venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=cfg.gamma)
    return venv
