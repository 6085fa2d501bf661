"""The physics environment as a ``dm_env.Environment``: dm_control's ``rl.control.Environment``
over a decision-level ``Physics`` and ``Task`` (``load``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from dm_control.rl import control
from dm_env import specs
from gymnasium import spaces

from trailblaze.policy.mapping.actions import N_ACTIONS, NULL_ACTION
from trailblaze.sim.envs.gym_env import ExplorePhysicsEnv
from trailblaze.sim.go1.model import SIM_TIMESTEP_S
from trailblaze.sim.scenario.loading import Scenario

if TYPE_CHECKING:
    from dm_control import mujoco as dm_mujoco


def load(scenario: str | Path | Scenario = "quick", *, seed: int = 0,
         **env_kwargs: Any) -> control.Environment:
    """``Trailblaze/ExplorePhysics-v0`` as a dm_env environment (``dm_control.suite.load``'s
    shape): a ``control.Environment`` of a ``DecisionPhysics`` and an ``ExploreTask``.

    Why this shape. ``ExplorePhysicsEnv`` already is the harness (the runner's world set-up
    and decision step); wrapping the robot and arena again in ``dm_control.mjcf`` /
    ``composer`` would build a second harness beside it. What dm_control does here is what
    it is for: ``control.Environment`` runs the dm_env protocol (``reset`` -> FIRST, ``step``
    -> MID / LAST, the first ``step`` and the one after LAST reset, the discount from
    ``Task.get_termination``: 0 when terminated, 1 when truncated) over its ``Physics`` /
    ``Task`` hooks, where one physics "step" is one decision, and ``physics.mujoco`` is a
    ``dm_control.mujoco.Physics`` over the episode's own ``MjData`` (named indexing,
    ``render``) without copying it.

    Episode e (counting from 0) uses seed ``seed + e``, as ``trailblaze eval`` does, so the
    first episode of ``load(seed=s)`` is ``reset(seed=s)`` of the Gymnasium env and
    ``trailblaze run --seed s``. ``env_kwargs``: the Gymnasium env's keyword arguments
    (``locomotion``, ``reward``, ``observation``, ``max_decisions``, ``record``, ...); the
    latest step's ``info`` is ``env.physics.info``.
    """
    gym_env = ExplorePhysicsEnv(scenario, **env_kwargs)
    return control.Environment(DecisionPhysics(gym_env), ExploreTask(gym_env, seed),
                               n_sub_steps=1)


class DecisionPhysics(control.Physics):
    """dm_control's ``Physics`` protocol at the level of decisions: ``set_control`` takes
    a_pi, ``step(n)`` takes n decisions (each one walk of many MuJoCo steps)."""

    def __init__(self, env: ExplorePhysicsEnv) -> None:
        self.env = env
        self._action = NULL_ACTION
        self.observation: dict[str, np.ndarray] = {}
        self.reward = 0.0
        self.terminated = self.truncated = False
        self.info: dict[str, Any] = {}
        self._mujoco: dm_mujoco.Physics | None = None

    def new_episode(self, seed: int) -> None:
        """Build the episode of ``seed`` (a new world: the arena differs per seed)."""
        self.observation, self.info = self.env.reset(seed=seed)
        self.reward, self.terminated, self.truncated = 0.0, False, False
        self._mujoco = None

    def set_control(self, control: Any) -> None:
        self._action = int(np.asarray(control))

    def step(self, n_sub_steps: int = 1) -> None:
        for _ in range(n_sub_steps):
            (self.observation, self.reward, self.terminated, self.truncated,
             self.info) = self.env.step(self._action)

    def time(self) -> float:
        st = self.env.state
        return st.sim_time_s if st is not None else 0.0

    def timestep(self) -> float:
        robot = self.env.robot
        return float(robot.model.opt.timestep) if robot is not None else SIM_TIMESTEP_S

    def reset(self) -> None:
        """Nothing to reset in place: ``ExploreTask.initialize_episode`` builds a new world."""

    def after_reset(self) -> None:
        """Nothing to do after a reset (the episode's first scan is part of building it)."""

    @property
    def mujoco(self) -> dm_mujoco.Physics:
        """The episode's MuJoCo world as a ``dm_control.mujoco.Physics`` sharing the robot's
        ``MjData`` (``physics.mujoco.named.data.xpos["go1/trunk"]``)."""
        if self.env.robot is None:
            raise RuntimeError("no episode yet: reset() first")
        if self._mujoco is None:
            # Imported here: dm_control.mujoco picks an OpenGL backend on import (and warns
            # on a headless machine); the decision loop never needs it.
            from dm_control import mujoco as dm_mujoco
            from dm_control.mujoco.wrapper import MjData

            self._mujoco = dm_mujoco.Physics(MjData(self.env.robot.data))
        return self._mujoco


class ExploreTask(control.Task):
    """The exploration task: specs from the Gymnasium spaces, the episode's seeds, reward and
    end from the env's step."""

    def __init__(self, env: ExplorePhysicsEnv, seed: int = 0) -> None:
        self._obs_spec = {k: _spec(k, box) for k, box in env.observation_space.spaces.items()}
        self.seed = int(seed)
        self.episodes = 0

    def initialize_episode(self, physics: DecisionPhysics) -> None:
        physics.new_episode(self.seed + self.episodes)
        self.episodes += 1

    def before_step(self, action: Any, physics: DecisionPhysics) -> None:
        physics.set_control(action)

    def action_spec(self, physics: DecisionPhysics) -> specs.DiscreteArray:
        return specs.DiscreteArray(N_ACTIONS, dtype=np.int64, name="action")

    def observation_spec(self, physics: DecisionPhysics) -> dict[str, specs.BoundedArray]:
        return dict(self._obs_spec)

    def get_observation(self, physics: DecisionPhysics) -> dict[str, np.ndarray]:
        return physics.observation

    def get_reward(self, physics: DecisionPhysics) -> float:
        return float(physics.reward)

    def get_termination(self, physics: DecisionPhysics) -> float | None:
        """dm_env's discount at the end: 0.0 terminated, 1.0 truncated, None running."""
        if physics.terminated:
            return 0.0
        return 1.0 if physics.truncated else None


def _spec(name: str, box: spaces.Box) -> specs.BoundedArray:
    """A Box as a BoundedArray (scalar bounds where the Box's are uniform)."""
    low = box.low.flat[0] if np.all(box.low == box.low.flat[0]) else box.low
    high = box.high.flat[0] if np.all(box.high == box.high.flat[0]) else box.high
    return specs.BoundedArray(box.shape, box.dtype, low, high, name=name)
