"""The explorer interface: what an explorer sees (``AgentView``) and what it must do.

Every explorer's move then goes through the safety filter
(``trailblaze.policy.mapping.safety_filter``); the grid world and the MuJoCo runner both call
``Explorer.act`` the same way.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from trailblaze.policy.graph.paper import MapContext
from trailblaze.policy.mapping.clearance import clear_moves
from trailblaze.policy.mapping.occupancy import OccupancyMap


@dataclass
class AgentView:
    """What an explorer may look at when it decides: the map, its cell, its own history."""

    map: OccupancyMap
    cell: tuple[int, int]
    visits: np.ndarray
    """(rows, cols) int32: decisions taken at each cell so far (this one included)."""
    step: int = 0
    """Decisions taken before this one."""
    _ctx: MapContext | None = field(default=None, repr=False)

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
