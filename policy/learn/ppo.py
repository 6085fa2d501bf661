"""PPO (stable-baselines3) with the GATv2 actor-critic on padded graph observations.

SB3 has no graph space, so the policy receives the padded Dict observation and turns it into
a sparse PyG batch itself (``policy.model.networks.to_batch``). The paper trained with skrl, whose
``mini_batches = 64`` is the number of mini-batches per epoch: SB3's ``batch_size`` is
therefore ``n_steps * n_envs // 64`` (``policy.learn.config.skrl_batch_size``).
Behaviour cloning of the actor is ``policy.learn.imitation``.
"""

from __future__ import annotations

from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.distributions import CategoricalDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from trailblaze.policy.model.networks import ActorCritic, NetConfig, to_batch


class _NoFeatures(BaseFeaturesExtractor):
    """Placeholder: the GNN reads the raw Dict observation."""

    def __init__(self, observation_space: spaces.Space) -> None:
        super().__init__(observation_space, features_dim=1)

    def forward(self, observations: Any) -> torch.Tensor:  # pragma: no cover - unused
        raise RuntimeError("GraphActorCriticPolicy does not use a features extractor")


class GraphActorCriticPolicy(ActorCriticPolicy):
    """SB3 actor-critic whose actor and critic are the GATv2 networks of ``model.networks``."""

    def __init__(self, observation_space: spaces.Dict, action_space: spaces.Discrete,
                 lr_schedule, net_config: dict | None = None, **kwargs: Any) -> None:
        self.net_config = NetConfig(**(net_config or {}))
        kwargs.setdefault("features_extractor_class", _NoFeatures)
        kwargs["ortho_init"] = False  # GATv2Conv keeps its own (glorot) initialisation
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build(self, lr_schedule) -> None:
        self.ac = ActorCritic(self.net_config)
        self.optimizer = self.optimizer_class(
            self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )

    def _dist(self, logits: torch.Tensor) -> CategoricalDistribution:
        return self.action_dist.proba_distribution(action_logits=logits)

    def forward(self, obs: dict, deterministic: bool = False):
        g = to_batch(obs)
        logits, _ = self.ac.policy(g)
        dist = self._dist(logits)
        actions = dist.get_actions(deterministic=deterministic)
        return actions, self.ac.critic(g).unsqueeze(-1), dist.log_prob(actions)

    def evaluate_actions(self, obs: dict, actions: torch.Tensor):
        g = to_batch(obs)
        logits, _ = self.ac.policy(g)
        dist = self._dist(logits)
        return self.ac.critic(g).unsqueeze(-1), dist.log_prob(actions), dist.entropy()

    def get_distribution(self, obs: dict) -> CategoricalDistribution:
        logits, _ = self.ac.policy(to_batch(obs))
        return self._dist(logits)

    def predict_values(self, obs: dict) -> torch.Tensor:
        return self.ac.critic(to_batch(obs)).unsqueeze(-1)


class GraphPPO(PPO):
    """PPO that can hold the actor still for the first updates while the critic warms up.

    Used after imitation: a random critic's advantages would otherwise undo the imitation.
    """

    def __init__(self, *args: Any, critic_warmup: int = 0, **kwargs: Any) -> None:
        self.critic_warmup = int(critic_warmup)
        self._updates_done = 0
        super().__init__(*args, **kwargs)

    def train(self) -> None:
        frozen = self._updates_done < self.critic_warmup
        actor = list(self.policy.ac.policy.parameters())
        if frozen:
            for p in actor:
                p.requires_grad_(False)
        try:
            super().train()
        finally:
            for p in actor:
                p.requires_grad_(True)
            self._updates_done += 1
