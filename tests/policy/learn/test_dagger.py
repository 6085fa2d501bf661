"""DAgger from the utility planner (policy.learn.dagger): labels are the teacher's moves."""

from __future__ import annotations

import numpy as np
import torch

from trailblaze.policy.explorers.utility import UtilityFrontierExplorer
from trailblaze.policy.graph.gain_clusters import N_FEATURES
from trailblaze.policy.learn.config import TrainConfig
from trailblaze.policy.learn.dagger import collect
from trailblaze.policy.model.networks import PolicyNet, trailblaze_net


def test_learner_rollouts_are_labelled_with_the_teachers_moves() -> None:
    cfg = TrainConfig(observation="trailblaze-v2")
    torch.manual_seed(0)
    learner = PolicyNet(trailblaze_net(N_FEATURES, 2))
    rng = np.random.default_rng(0)
    obs, acts, episodes = collect(cfg, UtilityFrontierExplorer(), 60, 0, learner, rng)
    assert len(acts) == 60 and episodes == 1
    # The teacher's move is the lowest utility_delta of every labelled state.
    delta = obs["x"][:, :9, N_FEATURES - 4]
    assert np.all(delta[np.arange(60), acts] == delta.min(axis=1))
    # An untrained learner does not walk the teacher's path: its states differ from the
    # teacher's own rollout.
    t_obs, t_acts, _ = collect(cfg, UtilityFrontierExplorer(), 60, 0, None, rng)
    assert not np.array_equal(t_obs["x"][-1], obs["x"][-1])
