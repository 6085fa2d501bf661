"""The training environments of a ``TrainConfig``: grid worlds in an SB3 vectorized env."""

from __future__ import annotations

from collections.abc import Callable

from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
from trailblaze.policy.learn.config import TrainConfig


def env_config(cfg: TrainConfig) -> GridEnvConfig:
    """The grid world a training run explores (paper defaults besides reward / observation)."""
    return GridEnvConfig(reward=cfg.reward, observation=cfg.observation,
                         max_frontiers=cfg.max_frontiers,
                         literal_potential=cfg.literal_potential)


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
