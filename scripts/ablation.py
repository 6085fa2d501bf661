"""Small ablation of the extended observation: behaviour cloning with feature groups removed.

Each variant clones the same nearest-frontier demonstrations with some inputs zeroed (at
training and at decision time), then runs on the same evaluation worlds. A cheap stand-in
for full PPO runs per variant, which the 2-core budget does not allow.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch

from scripts.quick_eval import evaluate_explorer
from trailblaze.policy.explorers.gnn import GNNExplorer
from trailblaze.policy.graph.extended import ExtendedGraphBuilder
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.learn.config import TrainConfig
from trailblaze.policy.learn.imitation import collect_demonstrations, imitate
from trailblaze.policy.learn.ppo import GraphActorCriticPolicy
from trailblaze.policy.model.networks import ActorCritic, trailblaze_net

VARIANTS = {
    "full": ([], []),
    "no path features (8-11, path edge attr)": ([8, 9, 10, 11], [1]),
    "no memory (12-14)": ([12, 13, 14], []),
    "paper features only": ([8, 9, 10, 11, 12, 13, 14], [1]),
}


class _Masked(ExtendedGraphBuilder):
    def __init__(self, cols: list[int], ecols: list[int]) -> None:
        super().__init__()
        self.cols, self.ecols = cols, ecols

    def build(self, ctx, visits=None):
        o = super().build(ctx, visits)
        return _zero(o, self.cols, self.ecols)


def _zero(o: dict, cols: list[int], ecols: list[int]) -> dict:
    o = dict(o)
    o["x"] = o["x"].copy()
    o["x"][..., cols] = 0.0
    o["edge_attr"] = o["edge_attr"].copy()
    o["edge_attr"][..., ecols] = 0.0
    return o


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--demos", type=int, default=6000)
    p.add_argument("--epochs", type=int, default=4)
    p.add_argument("--worlds", type=int, default=12)
    p.add_argument("--steps", type=int, default=1200)
    a = p.parse_args()
    torch.set_num_threads(1)
    cfg = TrainConfig(observation="trailblaze", seed=77)
    obs, acts = collect_demonstrations(cfg, a.demos)
    env = GridExploreEnv(observation="trailblaze")
    seeds = list(range(900_000, 900_000 + a.worlds))
    for name, (cols, ecols) in VARIANTS.items():
        torch.manual_seed(0)
        b = ExtendedGraphBuilder()
        net = trailblaze_net(b.n_features, b.edge_dim)
        policy = GraphActorCriticPolicy(env.observation_space, env.action_space, lambda _: 3e-4,
                                        net_config=net.to_dict())
        losses = imitate(policy, _zero(obs, cols, ecols), acts, a.epochs, 256, 1e-3,
                         np.random.default_rng(0))
        ac: ActorCritic = policy.ac
        meta = {"observation": "trailblaze", "net": net.to_dict()}
        ex = GNNExplorer(ac, meta, name=name)
        ex.builder = _Masked(cols, ecols)
        res = evaluate_explorer(ex, seeds, a.steps)
        res["bc_loss"] = round(losses[-1], 4)
        print(json.dumps(res), flush=True)



if __name__ == "__main__":
    main()
