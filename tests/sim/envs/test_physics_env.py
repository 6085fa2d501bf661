"""The physics as RL environments: ``Trailblaze/ExplorePhysics-v0`` (Gymnasium) and its dm_env
form (dm_control), on the quick scenario, real MuJoCo; planar except where legs matter."""

from __future__ import annotations

import unittest

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from dm_env import StepType, test_utils

import trailblaze
from trailblaze.envs import PHYSICS_ENV_ID
from trailblaze.policy.explorers.registry import make_explorer
from trailblaze.policy.gridworld.rewards import REWARDS
from trailblaze.sim.envs.dm_control_env import load
from trailblaze.sim.envs.gym_env import FALL_PENALTY, ExplorePhysicsEnv
from trailblaze.sim.episode.runner import build_setting, run_scenario
from trailblaze.sim.recording.reader import read_summary

TERMS = ("reward_unsafe", "reward_exp", "reward_step", "reward_fall")
BUMPY = {"arena.obstacles.cylinders.snap_to_cells": False, "arena.obstacles.cylinders.count": 8,
         "robot.footprint_m": [0.05, 0.05]}
"""Quick with off-cell cylinders and a tiny footprint: the filter lets the body touch them."""


def _planar(**kw: object) -> ExplorePhysicsEnv:
    kw.setdefault("max_decisions", 6)
    return ExplorePhysicsEnv("quick", locomotion="planar", **kw)


def _rollout(env: ExplorePhysicsEnv, seed: int, actions: list[int]) -> list[tuple]:
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, info)]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, info))
        if term or trunc:
            break
    return out


def test_registered_and_built_by_gym_make() -> None:
    assert PHYSICS_ENV_ID in gym.registry and trailblaze.__version__
    env = gym.make(PHYSICS_ENV_ID, locomotion="planar", max_decisions=2, observation="trailblaze")
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    with pytest.raises(ValueError, match="reward must be one of"):
        ExplorePhysicsEnv("quick", reward="nope")


def test_gymnasium_check_env() -> None:
    from gymnasium.utils.env_checker import check_env

    check_env(_planar(max_decisions=3), skip_render_check=True)


def test_sb3_check_env() -> None:
    from stable_baselines3.common.env_checker import check_env

    check_env(_planar(max_decisions=3), warn=False)


def test_sb3_ppo_learns_across_episodes() -> None:
    """PPO's rollouts span several episodes (its VecEnv resets at each end) and one update."""
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    model = PPO("MultiInputPolicy", _planar(max_decisions=5), n_steps=32, batch_size=16,
                n_epochs=1, seed=0, device="cpu")
    model.learn(32)
    assert model.num_timesteps == 32 and len(model.ep_info_buffer) >= 4


def test_same_seed_same_episode_other_seed_other_world() -> None:
    actions = [1, 3, 0, 5, 2, 7]
    a = _rollout(_planar(), 4, actions)
    b = _rollout(_planar(), 4, actions)
    assert len(a) == len(b) > 3
    for (oa, ra, ia), (ob, rb, ib) in zip(a, b, strict=True):
        assert ra == rb and ia == ib
        for k in oa:
            np.testing.assert_array_equal(oa[k], ob[k])
    c = _rollout(_planar(), 5, actions[:1])
    assert c[0][2]["cell"] != a[0][2]["cell"] or not np.array_equal(c[0][0]["x"], a[0][0]["x"])


@pytest.mark.parametrize("reward", ["sga", "sgpe", "fd"])
def test_reward_is_the_sum_of_its_terms(reward: str) -> None:
    assert reward in REWARDS
    rng = np.random.default_rng(0)
    steps = _rollout(_planar(reward=reward, max_decisions=8), 2, list(rng.integers(9, size=8)))
    assert any(i["intervened"] for _, _, i in steps[1:]) or reward == "fd"
    for _, r, info in steps[1:]:
        assert r == sum(info[t] for t in TERMS)
        assert info["reward_fall"] == 0.0 and not info["fell"]
        if reward.startswith("sg") and info["intervened"]:
            assert info["reward_unsafe"] == -1.0


def test_info_agrees_with_trailblaze_run(quick_scenario) -> None:
    s = quick_scenario("frontier", "planar", seed=1, decisions=12, **{
        k.replace(".", "__"): v for k, v in BUMPY.items()})
    summary = run_scenario(s, handle_signals=False).summary
    env = ExplorePhysicsEnv(s)
    explorer = make_explorer("frontier")
    explorer.reset(build_setting(s)[2])
    _, info = env.reset(seed=1)
    coverage, per_step, terminated, truncated = [], 0, False, False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(int(explorer.act(env.view())))
        coverage.append(info["coverage"])
        per_step += info["collisions_step"]
    assert summary["collisions"] > 0  # the comparison covers contacts
    assert coverage == summary["coverage_at_decision"]
    assert info["collisions"] == per_step == summary["collisions"]
    assert info["status"] == summary["status"] and terminated == (summary["status"] ==
                                                                  "target_reached")
    for key in ("interventions", "sim_time_s", "distance_m", "move_timeouts", "decisions"):
        assert info[key] == summary[key], key
    assert list(info["cell"]) == summary["final_cell"]


def test_legged_fall_terminates_with_the_fall_penalty() -> None:
    env = ExplorePhysicsEnv("quick", locomotion="legged", max_decisions=4)
    env.reset(seed=0)
    _, r, term, trunc, info = env.step(8)  # the null move: stands still, no fall
    assert not (term or trunc or info["fell"]) and r == sum(info[t] for t in TERMS)
    model, data = env.robot.model, env.robot.data
    qa = int(model.jnt_qposadr[model.body_jntadr[env.robot.trunk]])
    data.qpos[qa + 3: qa + 7] = [0.0, 1.0, 0.0, 0.0]  # pushed over: trunk upside down
    mujoco.mj_forward(model, data)
    feasible = np.flatnonzero(env.view().context.feasible[:8])
    _, r, term, trunc, info = env.step(int(feasible[0]))
    assert info["fell"] and term and not trunc and info["status"] == "fell"
    assert info["reward_fall"] == FALL_PENALTY and r == sum(info[t] for t in TERMS)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)


def test_recording_holds_the_episode(tmp_path) -> None:
    env = _planar(max_decisions=3, record=tmp_path / "ep{episode}.rrd")
    _rollout(env, 0, [1, 2, 3])
    env.reset(seed=1)
    env.close()
    first = read_summary(tmp_path / "ep0.rrd")
    assert first["explorer"] == "agent" and first["decisions"] == 3
    assert first["status"] == "budget_spent" and first["seed"] == 0
    assert read_summary(tmp_path / "ep1.rrd")["status"] == "interrupted"


def test_dm_env_matches_the_gymnasium_env() -> None:
    dm = load("quick", seed=6, locomotion="planar", max_decisions=4)
    actions = [2, 5, 1, 6, 0]
    gym_steps = _rollout(_planar(max_decisions=4), 6, actions)
    ts = dm.reset()
    assert ts.first()
    for a, (obs, r, info) in zip(actions, gym_steps[1:], strict=False):
        ts = dm.step(a)
        assert ts.reward == r and dm.physics.info == info
        for k in obs:
            np.testing.assert_array_equal(ts.observation[k], obs[k])
    assert ts.last() and ts.discount == 1.0  # truncated at the budget: discount 1
    trunk = dm.physics.env.robot.trunk
    np.testing.assert_array_equal(dm.physics.mujoco.data.xpos[trunk],
                                  dm.physics.env.robot.data.xpos[trunk])
    assert dm.physics.mujoco.named.data.xpos["go1/trunk"][2] > 0.2
    assert dm.step(0).step_type is StepType.FIRST  # after LAST: the next episode


class TestDmEnvMixin(test_utils.EnvironmentTestMixin, unittest.TestCase):
    """dm_env's own contract checks (FIRST / MID / LAST, specs of every value)."""

    def make_object_under_test(self):
        return load("quick", seed=0, locomotion="planar", max_decisions=3)

    def make_action_sequence(self):
        rng = np.random.default_rng(0)
        for _ in range(8):  # reaches LAST (3 decisions) and starts the next episode
            yield np.int64(rng.integers(9))
