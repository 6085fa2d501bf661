"""The Gymnasium grid world Trailblaze/GridExplore-v0 (trailblaze.policy.gridworld.env)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

from trailblaze.envs import GRID_ENV_ID as ENV_ID
from trailblaze.policy.explorers.classical import FrontierExplorer
from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
from trailblaze.policy.mapping.frontiers import coverage
from trailblaze.policy.mapping.grid import FREE
from trailblaze.policy.mapping.worlds import WorldConfig

SMALL = GridEnvConfig(
    world=WorldConfig(rows=12, cols=12, circles=5, radius=(0.5, 1.5)),
    lidar_range=3.0,
    lidar_beams=180,
    max_frontiers=48,
    max_steps=300,
)


def test_gymnasium_check_env() -> None:
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error", category=UserWarning)
        check_env(GridExploreEnv(SMALL), skip_render_check=True)


def test_sb3_check_env() -> None:
    from stable_baselines3.common.env_checker import check_env

    # SB3 warns that the padded graph arrays are not images or flat vectors (the GNN policy
    # reads them itself); anything that breaks its API contract raises.
    check_env(GridExploreEnv(SMALL), warn=False)


def test_registered_id_makes_the_env() -> None:
    env = gym.make(ENV_ID, config=SMALL)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert isinstance(env.unwrapped, GridExploreEnv)
    env.close()


def _rollout(seed: int, steps: int = 200):
    env = GridExploreEnv(SMALL)
    rng = np.random.default_rng(seed + 1)
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, False, False, info)]
    for _ in range(steps):
        step = env.step(int(rng.integers(9)))
        out.append(step)
        if step[2] or step[3]:
            obs, info = env.reset()
            out.append((obs, 0.0, False, False, info))
    return env, out


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b)
    return a == b


def test_same_seed_same_episode() -> None:
    (ea, ra), (eb, rb) = _rollout(11), _rollout(11)
    assert np.array_equal(ea.world.occupied, eb.world.occupied)
    assert len(ra) == len(rb)
    for sa, sb in zip(ra, rb, strict=True):
        for xa, xb in zip(sa, sb, strict=True):
            assert _same(xa, xb)
    _, rc = _rollout(12)
    assert not all(_same(a[0], c[0]) for a, c in zip(ra, rc, strict=False))


def test_observations_in_space_and_terms_sum() -> None:
    env, steps = _rollout(5, 200)
    space = env.observation_space
    for obs, r, _, _, info in steps:
        assert space.contains(obs)
        terms = [info["reward_unsafe"], info["reward_exp"], info["reward_step"]]
        assert sum(terms) == r
        assert sum(t != 0 for t in terms) <= 1
        assert 0.0 <= info["coverage"] <= 1.0
        assert info["intervened"] == (info["a_pi"] != info["a_sigma"])


def test_step_invariants_against_the_map() -> None:
    env = GridExploreEnv(SMALL)
    env.reset(seed=2)
    rng = np.random.default_rng(0)
    known = env.map.known_count()
    for _ in range(150):
        prev = env.cell
        a = int(rng.integers(9))
        _, r, term, trunc, info = env.step(a)
        # The move taken is the filtered one and lands on known free ground in the truth.
        di, dj = np.subtract(env.cell, prev)
        assert 3 * (di + 1) + (dj + 1) == info["a_sigma"]
        assert env.map.state[env.cell] == FREE and not env.world.occupied[env.cell]
        now = env.map.known_count()
        assert info["n_discovered"] == now - known
        known = now
        assert info["coverage"] == coverage(env.map.state, env.world.occupied)
        assert info["reward_unsafe"] == (-1.0 if info["intervened"] else 0.0)  # sga is gated
        if term or trunc:
            break


def _open_config(**kw) -> GridEnvConfig:
    base = dict(world=WorldConfig(rows=8, cols=8, circles=0), lidar_range=2.0, lidar_beams=180,
                max_frontiers=32)
    return GridEnvConfig(**{**base, **kw})


def test_terminates_at_target_coverage() -> None:
    env = GridExploreEnv(_open_config(max_steps=500))
    env.reset(seed=0, options={"start": (0, 0)})
    ex = FrontierExplorer()
    for _ in range(500):
        _, r, term, trunc, info = env.step(ex.act(env.view()))
        assert not trunc
        if info["coverage"] >= 0.98:
            assert term and info["reward_exp"] == 100.0 and r == 100.0
            break
        assert not term
    else:
        pytest.fail("frontier explorer never covered an empty 8 x 8 arena")
    assert env.steps < 100


def test_truncates_at_max_steps() -> None:
    env = GridExploreEnv(_open_config(max_steps=5, target_coverage=0.999))
    env.reset(seed=0, options={"start": (0, 0)})
    for t in range(1, 6):
        _, _, term, trunc, info = env.step(4)  # stand still: nothing new is ever seen
        assert not term
        assert trunc == (t == 5)
        assert info["steps"] == t


def test_no_termination_when_disabled() -> None:
    env = GridExploreEnv(_open_config(max_steps=3, terminate_on_coverage=False,
                                      lidar_range=20.0))
    env.reset(seed=0)
    assert env.coverage == 1.0
    flags = [env.step(4)[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]


def test_bad_action_rejected() -> None:
    env = GridExploreEnv(SMALL)
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(9)


def test_agent_never_enters_an_obstacle_with_the_default_lidar() -> None:
    for seed in range(3):
        env = GridExploreEnv(SMALL)
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(200):
            env.step(int(rng.integers(9)))
            assert not env.world.occupied[env.cell]


def test_agent_never_enters_an_obstacle_with_sparse_beams() -> None:
    cfg = GridEnvConfig(world=WorldConfig(rows=15, cols=15, circles=8, radius=(0.5, 1.5)),
                        lidar_beams=8, max_frontiers=64)
    for seed in range(3):
        env = GridExploreEnv(cfg)
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(200):
            env.step(int(rng.integers(9)))
            assert not env.world.occupied[env.cell], (seed, env.cell)
