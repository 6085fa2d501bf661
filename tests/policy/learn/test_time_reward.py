"""Training for the steps to a coverage target: ``--reward time`` with ``--target-coverage``."""

from __future__ import annotations

import pytest

from trailblaze.policy.explorers.classical import FrontierExplorer
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.learn.config import ConfigError, TrainConfig
from trailblaze.policy.learn.vec_env import env_config


def test_an_episode_returns_minus_its_steps_to_the_target() -> None:
    cfg = TrainConfig(reward="time", target_coverage=0.5, observation="trailblaze")
    env = GridExploreEnv(env_config(cfg))
    assert env.cfg.target_coverage == 0.5
    env.reset(seed=3)
    teacher = FrontierExplorer()
    total, steps, done = 0.0, 0, False
    while not done:
        _, r, term, trunc, info = env.step(teacher.act(env.view()))
        total, steps, done = total + r, steps + 1, term or trunc
    assert term and 0.5 <= info["coverage"] < 0.6
    assert total == -(steps - 1)


@pytest.mark.parametrize("value", [0.0, 1.2])
def test_target_coverage_outside_the_unit_interval_is_refused(value) -> None:
    with pytest.raises(ConfigError, match="target_coverage"):
        TrainConfig(target_coverage=value).validate()
