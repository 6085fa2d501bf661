"""The Gymnasium grid world ``Trailblaze/GridExplore-v0``: the paper's training environment.

Discrete(9) moves (``policy.mapping.actions``), the exploration graph as a padded Dict observation
(``policy.graph.paper``), the safety filter applied to every move, one of the eight rewards
(``policy.gridworld.rewards``) with each term in ``info``; terminated at rho >= rho* (0.98),
truncated after ``max_steps`` (2,500) decisions.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from trailblaze.policy.explorers.base import AgentView
from trailblaze.policy.explorers.episode import Episode
from trailblaze.policy.graph import OBSERVATIONS  # noqa: F401 - its home moved; re-exported
from trailblaze.policy.graph.builders import make_graph_builder
from trailblaze.policy.graph.paper import GraphBuilder
from trailblaze.policy.gridworld.rewards import RewardConfig, StepOutcome, reward_terms
from trailblaze.policy.mapping.actions import ACTIONS, N_ACTIONS, NULL_ACTION
from trailblaze.policy.mapping.frontiers import coverage
from trailblaze.policy.mapping.grid_lidar import GridLidar
from trailblaze.policy.mapping.grid_scan import GridScanner
from trailblaze.policy.mapping.occupancy import OccupancyMap
from trailblaze.policy.mapping.worlds import World, WorldConfig, generate_world, random_start


@dataclass(frozen=True)
class GridEnvConfig:
    """Everything that defines a grid-world episode (paper defaults)."""

    world: WorldConfig = WorldConfig()
    """Random arena generator settings."""
    lidar_range: float = 5.0
    """LiDAR range l, metres."""
    lidar_beams: int = 360
    """Beams per 360-degree scan."""
    reward: str = "sga"
    """One of the eight reward formulations."""
    literal_potential: bool = False
    """Use the potential-field sign as printed in the paper (see ``policy.gridworld.rewards``)."""
    observation: str = "paper"
    """``paper`` (the paper's graph) or ``trailblaze`` (our extended graph)."""
    max_frontiers: int = 256
    """Frontier nodes kept in the padded observation (the nearest ones)."""
    k: int = 3
    """Half-width of the (2k+1)^2 neighbourhood of the node features."""
    target_coverage: float = 0.98
    """rho*: the episode terminates when coverage reaches it."""
    max_steps: int = 2500
    """n_s*: decisions before truncation."""
    terminate_on_coverage: bool = True
    """Stop at rho*; evaluation sets False to run the whole step budget, as the paper did."""
    world_maker: Callable[[int], World] | None = None
    """Draws each episode's world from a seed (indoor floor plans, a folder of maps: training
    with ``--worlds``), the seed drawn from the env's own stream; None: ``world``'s forest."""


def observation_space(builder: GraphBuilder) -> spaces.Dict:
    """Fixed-shape Dict space of the padded graph (SB3 has no Graph space)."""
    n, e, f = builder.max_nodes, builder.max_edges, builder.n_features
    return spaces.Dict(
        {
            "x": spaces.Box(0.0, 1.0, (n, f), np.float32),
            "node_mask": spaces.Box(0.0, 1.0, (n,), np.float32),
            "edge_index": spaces.Box(0, n - 1, (2, e), np.int64),
            "edge_attr": spaces.Box(0.0, 1e4, (e, builder.edge_dim), np.float32),
            "edge_mask": spaces.Box(0.0, 1.0, (e,), np.float32),
            "action_mask": spaces.Box(0.0, 1.0, (N_ACTIONS,), np.float32),
        }
    )


class GridExploreEnv(gym.Env):
    """Grid-world exploration with a safety filter (the paper's Gymnasium environment)."""

    metadata = {"render_modes": []}

    def __init__(self, config: GridEnvConfig | None = None, **overrides: Any) -> None:
        cfg = config or GridEnvConfig()
        if overrides:
            from dataclasses import replace

            cfg = replace(cfg, **overrides)
        self.cfg = cfg
        self.reward_cfg = RewardConfig(cfg.reward, literal_potential=cfg.literal_potential)
        self.builder = make_graph_builder(cfg)
        self.lidar = GridLidar(cfg.lidar_range, cfg.lidar_beams)
        self._scanner = GridScanner(self.lidar)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self.observation_space = observation_space(self.builder)
        self.world: World | None = None
        self._episode = Episode(self, cfg.k, incremental=True)
        """The episode in progress; this env is its platform (``scan``, ``move``)."""

    # -- episode -----------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = options or {}
        self.world = options.get("world") or (
            generate_world(self.np_random, self.cfg.world) if self.cfg.world_maker is None
            else self.cfg.world_maker(int(self.np_random.integers(2**31 - 1))))
        start = options.get("start")
        start = tuple(start) if start is not None else random_start(self.world, self.np_random)
        self._scanned = np.zeros(self.world.grid.shape, dtype=bool)
        ep = self._episode
        ep.reset(OccupancyMap(self.world.grid, self.cfg.lidar_range + 1), start)
        self._potential = ep.context.potential()
        self.coverage = coverage(ep.map.state, self.world.occupied)
        return self._obs(), self._info(0, {"reward_unsafe": 0.0, "reward_exp": 0.0,
                                            "reward_step": 0.0}, NULL_ACTION, NULL_ACTION)

    # -- the grid world as the episode's platform ----------------------------------------------
    def scan(self, ep: Episode) -> int:
        """The grid LiDAR from the centre of the agent's cell (``Platform.scan``)."""
        # A scan from a cell already scanned from is the same scan again, and integrating a
        # scan twice changes nothing: skip it (exact in the grid world).
        cell = ep.cell
        if self._scanned[cell]:
            return 0
        self._scanned[cell] = True
        g = self.world.grid
        origin = np.array([g.origin[0] + (cell[1] + 0.5) * g.resolution,
                           g.origin[1] + (cell[0] + 0.5) * g.resolution])
        return self._scanner.scan_into(ep.map, self.world.occupied, g, origin)

    def move(self, ep: Episode, action: int) -> tuple[int, int]:
        """One cell along the move (``Platform.move``): the grid agent always arrives."""
        di, dj = ACTIONS[action]
        return (ep.cell[0] + int(di), ep.cell[1] + int(dj))

    def before_move(self, ep: Episode, a_pi: int, a_sigma: int) -> None:
        """Nothing to do between the filter and the move (``Platform.before_move``)."""

    # -- the episode's state, as attributes of the env -------------------------------------
    @property
    def map(self) -> OccupancyMap:
        return self._episode.map

    @property
    def cell(self) -> tuple[int, int]:
        return self._episode.cell

    @property
    def visits(self) -> np.ndarray:
        return self._episode.visits

    @property
    def steps(self) -> int:
        return self._episode.steps

    @property
    def interventions(self) -> int:
        return self._episode.interventions

    def view(self) -> AgentView:
        """The explorer's view of the current state (for the classical explorers)."""
        return self._episode.view()

    def step(self, action):
        a_pi = int(action)
        if not 0 <= a_pi < N_ACTIONS:
            raise ValueError(f"action must be in 0..8, got {action}")
        ep = self._episode
        prev_phi = self._potential
        res = ep.step(a_pi)
        n_d = res.n_discovered
        if res.a_sigma != NULL_ACTION:  # the map and the cell changed; a null move keeps both
            self._potential = ep.context.potential()
            if n_d:
                self.coverage = coverage(ep.map.state, self.world.occupied)
        outcome = StepOutcome(
            intervened=res.intervened,
            coverage=self.coverage,
            target_coverage=self.cfg.target_coverage,
            n_discovered=n_d,
            potential_prev=prev_phi,
            potential=self._potential,
            frontiers_prev=len(res.prev_context.frontier_cells),
            frontiers=len(ep.context.frontier_cells),
        )
        terms = reward_terms(self.reward_cfg, outcome)
        r = float(sum(terms.values()))
        terminated = bool(
            self.cfg.terminate_on_coverage and self.coverage >= self.cfg.target_coverage
        )
        truncated = bool(not terminated and ep.steps >= self.cfg.max_steps)
        return self._obs(), r, terminated, truncated, self._info(n_d, terms, a_pi, res.a_sigma)

    def _obs(self) -> dict[str, np.ndarray]:
        ep = self._episode
        return self.builder.build(ep.context, ep.visits)

    def _info(self, n_d: int, terms: dict, a_pi: int, a_sigma: int) -> dict[str, Any]:
        ep = self._episode
        return {
            "coverage": self.coverage,
            "n_discovered": n_d,
            "intervened": a_pi != a_sigma,
            "a_pi": a_pi,
            "a_sigma": a_sigma,
            "frontiers": len(ep.context.frontier_cells),
            "steps": ep.steps,
            "interventions": ep.interventions,
            "cell": ep.cell,
            **terms,
        }
