"""Milliseconds per PPO mini-batch step (forward, backward, Adam) on one stored rollout slice."""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from trailblaze.console import logger, setup
from trailblaze.policy.explorers.classical import RandomExplorer
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.model.networks import PAPER_NET, ActorCritic, GATStack, to_batch

log = logger(__name__)


def observations(n: int, seed: int) -> dict[str, torch.Tensor]:
    """``n`` paper observations along random-move episodes (the early, exploring phase)."""
    env = GridExploreEnv(observation="paper")
    obs, _ = env.reset(seed=seed)
    rng, out = np.random.default_rng(seed), []
    explorer = RandomExplorer()
    explorer.reset(rng)
    for _ in range(n):
        obs, _, done, trunc, _ = env.step(explorer.act(env.view()))
        out.append(obs)
        if done or trunc:
            obs, _ = env.reset(seed=int(rng.integers(1 << 30)))
    return {k: torch.as_tensor(np.stack([o[k] for o in out])) for k in out[0]}


def step_ms(obs: dict[str, torch.Tensor], batch: int, steps: int, seed: int) -> float:
    """Median CPU ms of one gradient step of policy + critic on ``batch`` graphs."""
    torch.manual_seed(seed)
    ac = ActorCritic(PAPER_NET)
    opt = torch.optim.Adam(ac.parameters(), lr=3e-4)
    rng = np.random.default_rng(seed)
    n = obs["x"].shape[0]
    times = []
    for _ in range(steps):
        idx = torch.as_tensor(rng.choice(n, batch, replace=False))
        t0 = time.process_time()
        g = to_batch({k: v[idx] for k, v in obs.items()})
        logits, _ = ac.policy(g)
        dist = torch.distributions.Categorical(logits=logits)
        loss = (-dist.log_prob(torch.zeros(batch, dtype=torch.long)).mean()
                + ac.critic(g).pow(2).mean())
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(ac.parameters(), 0.5)
        opt.step()
        times.append(time.process_time() - t0)
    return 1000 * float(np.median(times))


def main() -> None:
    p = argparse.ArgumentParser(
        description=__doc__,
        epilog="examples:\n  python scripts/update_speed.py --steps 100\n"
               "  python scripts/update_speed.py --eager   # attention without the fused pass",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=1024)
    p.add_argument("--batch", type=int, default=64)
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eager", action="store_true", help="attention without the fused pass")
    a = p.parse_args()
    setup()
    torch.set_num_threads(1)
    GATStack.fused = not a.eager
    obs = observations(a.n, a.seed)
    step_ms(obs, a.batch, 3, a.seed)  # compile the fused pass (cached on disk) and warm up
    log.info("%s: %.2f CPU ms per mini-batch of %d", "eager" if a.eager else "fused",
             step_ms(obs, a.batch, a.steps, a.seed), a.batch)


if __name__ == "__main__":
    main()
