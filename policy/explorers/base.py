"""The explorer interface: what an explorer sees (``AgentView``) and what it must do.

Every explorer's move then goes through the safety filter
(``trailblaze.policy.mapping.safety_filter``); the grid world and the MuJoCo runner both call
``Explorer.act`` the same way. The view's public fields (``state``, ``cell``, ``visits``,
``step``, ``frontier``, ``feasible``, ``moves``) are a stable API for plugin explorers
(docs/PLUGINS.md); ``map``, ``context`` and ``edges`` are internals that may change.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from trailblaze.policy.graph.paper import ExplorationGraph, GraphBuilder, MapContext
from trailblaze.policy.mapping.actions import ACTIONS, N_ACTIONS
from trailblaze.policy.mapping.clearance import clear_moves
from trailblaze.policy.mapping.occupancy import OccupancyMap


def _readonly(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a`` (no copy; ``a`` itself stays writeable)."""
    v = a.view()
    v.flags.writeable = False
    return v


_MOVES = _readonly(ACTIONS)


@dataclass
class AgentView:
    """What an explorer may look at when it decides: the map, its cell, its own history.

    Valid for this decision only: the arrays are read-only views of the live map, which the
    next move changes (copy what you keep).
    """

    map: OccupancyMap
    cell: tuple[int, int]
    """(row, col) of the agent's cell."""
    visits: np.ndarray
    """(rows, cols) int32, read-only: decisions taken at each cell so far (this one
    included)."""
    step: int = 0
    """Decisions taken before this one."""
    _ctx: MapContext | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.visits.flags.writeable:
            self.visits = _readonly(self.visits)

    @property
    def state(self) -> np.ndarray:
        """(rows, cols) int8, read-only: -1 unknown, 0 free, 1 occupied, as navigation sees
        the map (``OccupancyMap.nav_state``: a free cell the body cannot stand in reads 1)."""
        return _readonly(self.context.state)

    @property
    def frontier(self) -> np.ndarray:
        """(rows, cols) bool, read-only: frontier cells (free, next to an unknown cell)."""
        return _readonly(self.context.frontier)

    @property
    def feasible(self) -> np.ndarray:
        """(9,) bool, read-only: the moves the safety filter allows now, by move index."""
        return _readonly(self.context.feasible)

    @property
    def moves(self) -> np.ndarray:
        """(9, 2) int64, read-only: (d_row, d_col) of each move index; 4 is the null move."""
        return _MOVES

    @property
    def edges(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(east_blocked, north_blocked) paths of a map with body clearance, else None."""
        if self.map.clearance <= 0:
            return None
        return self.map.east_blocked, self.map.north_blocked

    @property
    def context(self) -> MapContext:
        """Frontiers, feasible moves and window counts of the map as navigation sees it
        (``OccupancyMap.nav_state``: cells too close to an obstacle read as occupied; with a
        body clearance, only moves whose path is clear are feasible), computed once."""
        if self._ctx is None:
            move_ok = clear_moves(self.map, self.cell) if self.map.clearance > 0 else None
            self._ctx = MapContext.build(self.map.nav_state(), self.cell, move_ok=move_ok)
        return self._ctx


class Explorer(ABC):
    """Chooses a_pi. Stateless explorers ignore ``reset``."""

    name: str = "explorer"

    def reset(self, rng: np.random.Generator) -> None:  # noqa: B027 - optional hook
        """Start a new episode; all randomness comes from ``rng``."""

    @abstractmethod
    def act(self, view: AgentView) -> int:
        """The proposed move index in ``policy.mapping.actions`` (before the safety filter)."""


class GraphPolicyExplorer(Explorer):
    """What every graph-network explorer shares (the shipped GNN, an exported ONNX policy):
    the graph of the view for its builder, and a move drawn from the move probabilities.
    Subclasses set ``builder``, ``greedy`` and ``rng``."""

    builder: GraphBuilder
    greedy: bool = False
    rng: np.random.Generator

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def _graph(self, view: AgentView) -> ExplorationGraph:
        ctx = view.context
        if ctx.counts.k != self.builder.k:
            ctx = MapContext.build(view.map.state, view.cell, self.builder.k)
        return self.builder.graph(ctx, view.visits)

    def _choose(self, p: np.ndarray) -> int:
        """The most probable move when greedy, else one draw from ``rng`` (inverse CDF), so
        two explorers with the same probabilities and generator take the same moves."""
        if self.greedy:
            return int(np.argmax(p))
        c = np.cumsum(p)
        return int(min(np.searchsorted(c, self.rng.random() * c[-1], side="right"),
                       N_ACTIONS - 1))
