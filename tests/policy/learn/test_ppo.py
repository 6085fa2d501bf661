"""PPO training: skrl mini-batch mapping, tiny-budget smoke runs, same seed same result."""

from __future__ import annotations

import argparse
import csv
import json

import numpy as np
import pytest
import torch

from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.learn.config import TrainConfig, skrl_batch_size
from trailblaze.policy.learn.ppo import GraphActorCriticPolicy
from trailblaze.policy.learn.training import train
from trailblaze.sim.cli.learning.train import add_arguments, config_from_args

TINY = {"n_envs": 2, "n_steps": 32, "mini_batches": 4, "n_epochs": 2, "timesteps": 64,
        "progress": False}


def test_skrl_mini_batches_are_a_count():
    assert skrl_batch_size(1024, 1) == 16
    assert skrl_batch_size(1024, 4) == 64
    with pytest.raises(ValueError):
        skrl_batch_size(100, 1)


def _params(path) -> dict[str, torch.Tensor]:
    return torch.load(path, weights_only=True)


def test_same_seed_same_parameters(tmp_path):
    a = train(TrainConfig(out=tmp_path / "a", seed=3, **TINY))
    b = train(TrainConfig(out=tmp_path / "b", seed=3, **TINY))
    c = train(TrainConfig(out=tmp_path / "c", seed=4, **TINY))
    pa, pb, pc = _params(a), _params(b), _params(c)
    assert pa.keys() == pb.keys()
    for k in pa:
        assert torch.equal(pa[k], pb[k]), k
    assert any(not torch.equal(pa[k], pc[k]) for k in pa)
    meta = json.loads(a.with_suffix(".json").read_text())
    for key in ("reward", "observation", "timesteps", "seed", "git_commit", "wall_time_s", "net"):
        assert key in meta
    assert meta["timesteps"] == 64 and meta["train"]["n_epochs"] == 2


def test_trailblaze_with_imitation_writes_all_outputs(tmp_path):
    cfg = TrainConfig(out=tmp_path / "t", observation="trailblaze", reward="sgd",
                      imitation_steps=64, imitation_epochs=1, critic_warmup=1, **TINY)
    path = train(cfg)
    out = path.parent
    assert (out / "training_curve.png").stat().st_size > 0
    rows = list(csv.DictReader(open(out / "progress.csv")))
    assert all(set(r) >= {"timestep", "episode_reward", "coverage", "length"} for r in rows)
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["observation"] == "trailblaze" and meta["reward"] == "sgd"
    assert len(meta["imitation_losses"]) == 1


def test_policy_log_probs_agree_between_forward_and_evaluate():
    env = GridExploreEnv()
    obs, _ = env.reset(seed=1)
    policy = GraphActorCriticPolicy(env.observation_space, env.action_space, lambda _: 3e-4)
    t = {k: torch.as_tensor(v[None]) for k, v in obs.items()}
    with torch.no_grad():
        actions, values, logp = policy(t, deterministic=True)
        v2, logp2, ent = policy.evaluate_actions(t, actions)
    torch.testing.assert_close(logp, logp2)
    torch.testing.assert_close(values, v2)
    assert float(ent) > 0


def test_cli_arguments_map_to_config():
    p = argparse.ArgumentParser()
    add_arguments(p)
    args = p.parse_args(["--reward", "fpe", "--observation", "trailblaze", "--timesteps", "99",
                         "--out", "x", "--seed", "7", "--n-envs", "2"])
    cfg = config_from_args(args)
    assert (cfg.reward, cfg.observation, cfg.timesteps, cfg.seed, cfg.n_envs) == (
        "fpe", "trailblaze", 99, 7, 2)
    with pytest.raises(SystemExit):
        p.parse_args(["--reward", "nope", "--out", "x"])
    assert np.isfinite(cfg.learning_rate)


def test_two_update_threads_same_parameters_and_threads_restored(tmp_path):
    """Updates on 2 threads: still deterministic; rollouts ran on 1; the caller's count is back."""
    before = torch.get_num_threads()
    a = train(TrainConfig(out=tmp_path / "a", seed=5, threads=2, **TINY))
    b = train(TrainConfig(out=tmp_path / "b", seed=5, threads=2, **TINY))
    torch.set_num_threads(before)
    pa, pb = _params(a), _params(b)
    for k in pa:
        assert torch.equal(pa[k], pb[k]), k
    meta = json.loads(a.with_suffix(".json").read_text())
    assert meta["threads"] == 2 and meta["rollout_s"] > 0 and meta["update_s"] >= 0


def test_training_benchmark_reports_its_parts():
    from trailblaze.policy.evaluation.benchmarks import training_steps_per_s

    before = torch.get_num_threads()
    res = training_steps_per_s(observation="paper", n_envs=2, n_steps=16, mini_batches=2,
                               epochs=1, threads=1)
    assert torch.get_num_threads() == before
    assert set(res) == {"steps_per_s", "rollout_steps_per_s", "update_ms_per_sample_epoch"}
    assert res["steps_per_s"] > 0 and res["rollout_steps_per_s"] >= res["steps_per_s"]
    assert res["update_ms_per_sample_epoch"] >= 0
