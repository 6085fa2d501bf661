"""The paper's Table "Parameters" (environment, training, reward) and its GATv2 Table, pinned:
the defaults of ``trailblaze train`` and of the grid world are the paper's values, written
here (and in docs/TRAINING.md, "The paper's Table") so a changed default fails."""

from __future__ import annotations

import pytest

from trailblaze.policy.gridworld.env import GridEnvConfig
from trailblaze.policy.gridworld.rewards import RewardConfig
from trailblaze.policy.learn.config import TrainConfig
from trailblaze.policy.learn.vec_env import env_config
from trailblaze.policy.model.networks import PAPER_NET, ActorCritic

ENVIRONMENT = {"h": 50, "w": 50, "n_o": 45, "r_min_max_m": (1.0, 3.0), "l": 5.0,
               "rho_star": 0.98, "n_s_star": 2500, "k": 3, "r_g_m": 1.0}
TRAINING = {"rollouts": 1024, "mini_batches": 64, "learning_rate": 3e-4, "learning_epochs": 8,
            "discount": 0.99, "timesteps": 400_000, "epsilon": 0.2}
REWARD = {"r_unsafe": -1.0, "r0": -0.5, "r_exp": 100.0}
GATV2 = [  # (input dim, output dim, heads, activation) per layer
    (8, 16, 4, "ReLU"),
    (64, 1, 1, None),
]


def _environment(env: GridEnvConfig) -> dict:
    w = env.world
    return {"h": w.rows, "w": w.cols, "n_o": w.circles, "r_min_max_m": tuple(w.radius),
            "l": env.lidar_range, "rho_star": env.target_coverage, "n_s_star": env.max_steps,
            "k": env.k, "r_g_m": w.resolution}


def test_environment_defaults_are_the_table() -> None:
    assert _environment(GridEnvConfig()) == ENVIRONMENT
    assert _environment(env_config(TrainConfig())) == ENVIRONMENT  # what train explores
    assert GridEnvConfig().world.boxes == 0  # circles only, as the paper's arenas


def test_training_defaults_are_the_table() -> None:
    c = TrainConfig()
    got = {"rollouts": c.n_steps, "mini_batches": c.mini_batches,
           "learning_rate": c.learning_rate, "learning_epochs": c.n_epochs,
           "discount": c.gamma, "timesteps": c.timesteps, "epsilon": c.clip_range}
    assert got == TRAINING
    # skrl's mini-batches are a count: 1024 x 4 envs / 64 = 64 graphs per gradient step
    assert c.batch_size == c.n_steps * c.n_envs // TRAINING["mini_batches"]
    assert c.reward == "sga" and c.observation == "paper" and c.imitation_steps == 0
    assert c.literal_potential is False  # our reading of the sign (docs/TRAINING.md)


def test_reward_constants_are_the_table() -> None:
    r = RewardConfig("sga")
    assert {"r_unsafe": r.r_unsafe, "r0": r.r0, "r_exp": r.r_exp} == REWARD


def test_paper_network_is_the_gatv2_table() -> None:
    ac = ActorCritic(PAPER_NET)
    for stack in (ac.policy.gnn, ac.critic.gnn):
        convs = [stack.conv1, stack.conv2]
        assert stack.conv_mid is None and stack.head is None
        assert [(c.in_channels, c.heads) for c in convs] == [(8, 4), (64, 1)]
    layers = [(c.in_channels, c.out_channels, c.heads) for c in (ac.policy.gnn.conv1,
                                                                ac.policy.gnn.conv2)]
    assert layers == [(i, o, h) for i, o, h, _ in GATV2]
    # The critic's second layer is 16 wide, averaged over the waypoints, then Linear(16, 1).
    assert ac.critic.gnn.conv2.out_channels == PAPER_NET.critic_out == 16
    assert (ac.critic.value.in_features, ac.critic.value.out_features) == (16, 1)


@pytest.mark.parametrize("field", ["n_steps", "mini_batches", "learning_rate", "n_epochs",
                                   "gamma", "timesteps", "clip_range"])
def test_every_training_value_is_a_cli_default(field: str) -> None:
    from trailblaze.sim.cli.learning.train import options_table

    value = getattr(TrainConfig(), field)
    shown = f"{value:,}" if isinstance(value, int) and value >= 10_000 else str(value)
    row = next(r for r in options_table().splitlines() if f"`--{field.replace('_', '-')}`" in r)
    assert f"| {shown} |" in row
