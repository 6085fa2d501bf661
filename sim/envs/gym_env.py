"""The Gymnasium environment ``Trailblaze/ExplorePhysics-v0``: one step is one decision of the
MuJoCo robot (filter, walk, scan, map), the step ``trailblaze run`` takes."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from trailblaze.policy.explorers.base import AgentView
from trailblaze.policy.graph.builders import graph_builder
from trailblaze.policy.gridworld.env import observation_space
from trailblaze.policy.gridworld.rewards import RewardConfig, StepOutcome, reward_terms
from trailblaze.policy.mapping.actions import N_ACTIONS
from trailblaze.sim.episode.platform import RobotPlatform
from trailblaze.sim.episode.runner import (
    build_setting,
    decide,
    finished,
    log_setting,
    make_robot,
    start_episode,
)
from trailblaze.sim.episode.summary import RunState, build_summary
from trailblaze.sim.recording.null import NullRecorder
from trailblaze.sim.recording.writer import Recorder
from trailblaze.sim.scenario.loading import Scenario, load_scenario, override, resolve_scenario
from trailblaze.sim.scenario.provenance import sha256_file

FALL_PENALTY = -100.0
"""``reward_fall`` of a fall: minus the paper's r_exp (the class docstring says why)."""


class ExplorePhysicsEnv(gym.Env):
    """Exploration on the simulated Go1 in MuJoCo, one decision per step.

    ## Description
    The grid world ``Trailblaze/GridExplore-v0`` (``trailblaze.policy.gridworld.env``) with its
    agent replaced by the physics harness: each ``step(a_pi)`` is the runner's decision step
    (``trailblaze.sim.episode.runner.decide``: ``Episode.step`` on the ``RobotPlatform``): the
    body-aware safety filter turns a_pi into a_sigma, the walker (legged or planar) walks to
    the target cell's centre while the collision monitor counts contacts, the MuJoCo LiDAR
    scans from where the robot stopped and the scan goes into the occupancy map. The world
    comes from a scenario file (arena, start, robot, limits), set up by the same functions
    as ``trailblaze run`` (``build_setting``, ``make_robot``, ``start_episode``), so an
    episode of seed s with the moves a run's explorer chose is that run.

    ## Action space
    ``Discrete(9)``: the moves of ``trailblaze.policy.mapping.actions`` (8 neighbours, 8 =
    stay). Every action is legal; the safety filter replaces an infeasible one.

    ## Observation space
    The padded exploration graph as a ``Dict`` (``x``, ``node_mask``, ``edge_index``,
    ``edge_attr``, ``edge_mask``, ``action_mask``), the same space and builders as the grid
    world: ``observation="paper"`` (the paper's graph) or ``"trailblaze"`` (ours), with
    ``max_frontiers`` frontier nodes.

    ## Rewards
    One of the paper's eight formulations (``reward``: sge sgd sgpe sga fe fd fpe fa;
    ``trailblaze.policy.gridworld.rewards.reward_terms``, the grid world's function), with the
    terms in ``info`` (``reward_unsafe``, ``reward_exp``, ``reward_step``) plus our
    ``reward_fall``; the reward is their sum. The paper defines no fall (its agent moves on a
    grid), so ``reward_fall`` is ours: ``fall_penalty`` (default -100, minus r_exp) on the
    decision whose move ended in a fall, 0 otherwise. Ending the episode alone would not
    deter falling: under the sparse and step-penalty rewards (r0 = -0.5 per idle decision) an
    early end can pay more than exploring on, and a fall forfeits the mission as surely as
    reaching rho* completes it, hence the mirror of r_exp. ``fall_penalty=0`` gives the
    paper's rewards unchanged. A fall's decision discovers nothing (no scan after it).

    ## Episode end
    Terminated when coverage reaches the scenario's ``limits.target_coverage``, no reachable
    frontier is left (``explored``) or the robot fell (``info["fell"]``); truncated when the
    decision budget (``max_decisions``, default the scenario's ``limits.max_decisions``) or
    ``limits.max_sim_time_s`` is spent or the robot is stuck: the runner's statuses
    ``target_reached`` / ``explored`` / ``fell``, ``budget_spent`` and ``stuck``
    (``info["status"]``, ``"running"`` before the end). Stepping an ended episode raises.

    ## Info
    ``coverage``, ``collisions`` (contact events so far), ``collisions_step`` (this
    decision's), ``fell``, ``interventions``, ``intervened``, ``a_pi``, ``a_sigma``,
    ``n_discovered``, ``frontiers``, ``decisions``, ``sim_time_s``, ``cell`` (the agent's grid
    cell), ``distance_m``, ``move_timeouts``, ``status``, ``reason``, the reward terms.

    ## Arguments
    ``scenario``: a YAML path, a shipped scenario's name (``"quick"``) or a ``Scenario``;
    ``locomotion``: ``"legged"`` / ``"planar"`` (default: the scenario's); ``reward``,
    ``observation``, ``max_frontiers``, ``literal_potential`` as in the grid world;
    ``max_decisions``; ``fall_penalty``; ``record``: a Rerun ``.rrd`` path, rewritten each
    episode (``{episode}`` in the path numbers them instead), readable by ``trailblaze
    inspect`` (its summary's ``explorer`` is ``"agent"``).

    ``reset(seed=s)`` gives the world, start and noise of ``trailblaze run --seed s`` (the
    seed's named streams, ``RunStreams``); ``reset()`` draws the next episode's seed from the
    env's generator. ``options={"scenario_overrides": {"arena.obstacles.cylinders.count":
    5}}`` changes scenario fields (dotted paths, as ``--set``) for that episode only. A robot
    that falls while standing up (legged, before the first decision) raises RuntimeError.

    ## Version history
    * v0: first version (decision step of ``trailblaze run``, eight rewards + fall term).
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: str | Path | Scenario = "quick", *, locomotion: str | None = None,
                 reward: str = "sga", observation: str = "paper",
                 max_decisions: int | None = None, max_frontiers: int = 256,
                 literal_potential: bool = False, fall_penalty: float = FALL_PENALTY,
                 record: str | Path | None = None) -> None:
        if isinstance(scenario, Scenario):
            self._file, base, self._text, self._sha = "<scenario>", scenario, "", ""
        else:
            self._file = resolve_scenario(scenario)
            base = load_scenario(self._file)
            self._text = Path(self._file).read_text(encoding="utf-8")
            self._sha = sha256_file(Path(self._file))
        changes: dict[str, Any] = {}
        if locomotion is not None:
            changes["locomotion"] = locomotion
        if max_decisions is not None:
            changes["limits.max_decisions"] = max_decisions
        self.scenario = override(base, changes, file=self._file) if changes else base
        """The scenario every episode starts from (its ``seed`` is replaced by reset's)."""
        self.reward_cfg = RewardConfig(reward, literal_potential=literal_potential)
        self.fall_penalty = float(fall_penalty)
        self.builder = graph_builder(observation, max_frontiers)
        self.record = None if record is None else str(record)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self.observation_space = observation_space(self.builder)
        self.state: RunState | None = None
        """The episode's figures, as the runner keeps them (``state.episode``: the Episode)."""
        self.robot: RobotPlatform | None = None
        """The episode's platform: ``robot.model`` / ``robot.data`` are the MuJoCo world."""
        self.episodes = 0
        self._rec: Recorder = NullRecorder()
        self._done = True
        self._potential = 0.0
        self._t0 = 0.0

    # -- episode -----------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._finish_recording()
        self._done = True
        ep_seed = seed if seed is not None else int(self.np_random.integers(2**31 - 1))
        changes = {"seed": int(ep_seed), **(options or {}).get("scenario_overrides", {})}
        s = override(self.scenario, changes, file=self._file)
        arena, start, _ = build_setting(s, self._file)  # the explorer's stream is the agent's
        st = self.state = RunState(s, arena, start)
        self._rec = rec = self._recorder()
        self.robot = make_robot(st, None, rec, file=self._file)
        log_setting(rec, st, s.arena, self._text)
        self._t0 = time.perf_counter()
        ep = start_episode(st, self.robot)
        if ep is None:
            self._finish_recording()
            raise RuntimeError(f"seed {ep_seed}: the robot fell before its first decision "
                               f"({st.reason})")
        self.episodes += 1
        self._done = False
        self._potential = ep.context.potential()
        zero = {"reward_unsafe": 0.0, "reward_exp": 0.0, "reward_step": 0.0, "reward_fall": 0.0}
        return self._obs(), self._info(0, 0, -1, -1, False, zero)

    def step(self, action: Any):
        a_pi = int(action)
        if not 0 <= a_pi < N_ACTIONS:
            raise ValueError(f"action must be in 0..{N_ACTIONS - 1}, got {action}")
        if self._done:
            raise RuntimeError("the episode has ended: call reset() first")
        st = self.state
        ep = st.episode
        prev_phi, prev_collisions = self._potential, st.collisions
        res = decide(st, self.robot, a_pi)
        fell = res.ended
        if not fell:
            self._potential = ep.context.potential()
        outcome = StepOutcome(
            intervened=res.intervened, coverage=st.coverage,
            target_coverage=st.scenario.limits.target_coverage, n_discovered=res.n_discovered,
            potential_prev=prev_phi, potential=self._potential,
            frontiers_prev=len(res.prev_context.frontier_cells),
            frontiers=len(ep.context.frontier_cells))
        terms = reward_terms(self.reward_cfg, outcome)
        terms["reward_fall"] = self.fall_penalty if fell else 0.0
        reward = float(sum(terms.values()))
        ended = fell or finished(st)  # finished() sets target_reached / explored / ...
        terminated = fell or (ended and st.status in ("target_reached", "explored"))
        truncated = ended and not terminated
        self._done = ended
        info = self._info(res.n_discovered, st.collisions - prev_collisions, res.a_pi,
                          res.a_sigma, fell, terms)
        if ended:
            self._finish_recording()
        return self._obs(), reward, terminated, truncated, info

    def view(self) -> AgentView:
        """The explorer's view of the next decision (to drive the env with an explorer)."""
        return self.state.episode.view()

    def close(self) -> None:
        self._finish_recording()
        super().close()

    # -- helpers -------------------------------------------------------------------------------
    def _obs(self) -> dict[str, np.ndarray]:
        ep = self.state.episode
        return self.builder.build(ep.context, ep.visits)

    def _info(self, n_d: int, new_collisions: int, a_pi: int, a_sigma: int, fell: bool,
              terms: dict[str, float]) -> dict[str, Any]:
        st = self.state
        return {
            "coverage": st.coverage,
            "collisions": st.collisions,
            "collisions_step": new_collisions,
            "fell": fell,
            "interventions": st.interventions,
            "intervened": a_pi != a_sigma,
            "a_pi": a_pi,
            "a_sigma": a_sigma,
            "n_discovered": n_d,
            "frontiers": len(st.episode.context.frontier_cells),
            "decisions": st.decisions,
            "sim_time_s": st.sim_time_s,
            "cell": st.cell,
            "distance_m": st.distance_m,
            "move_timeouts": st.timeouts,
            "status": st.status if self._done else "running",
            "reason": st.reason if self._done else "",
            **terms,
        }

    def _recorder(self) -> Recorder:
        if self.record is None:
            return NullRecorder()
        return Recorder(self.record.replace("{episode}", str(self.episodes)))

    def _finish_recording(self) -> None:
        """The episode's summary into its recording, then close it (idempotent)."""
        rec, self._rec = self._rec, NullRecorder()
        if not rec.active:  # no recording, or this one already finished
            return
        st = self.state
        if not self._done:
            st.end("interrupted", "reset or closed before the episode ended")
        summary = build_summary(st.scenario, self._file, self._sha, None, None, st,
                                time.perf_counter() - self._t0)
        summary.update(explorer="agent", checkpoint=None)
        rec.log_summary(summary)
        rec.close()
