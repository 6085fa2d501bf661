"""One decision step, the same on every platform: the explorer's view, the safety filter, the
move, the scan from where the agent ended up, the map context of the next decision.

The grid world (``trailblaze.policy.gridworld.env``) and the physics runner
(``trailblaze.sim.episode.runner``) both run their episodes through ``Episode``; only the
platform differs, injected as a ``Platform`` (how to scan, how to move, what to do between
the filter and the move), in the spirit of dm_control's task hooks. The explorer itself is
called by the caller (``explorer.act(episode.view())``) so that a Gymnasium agent, a batched
evaluation and the runner can all drive the same step.

Order of one ``step(a_pi)``: a_sigma = filter(a_pi, feasible moves of the current context);
``platform.before_move``; the step and intervention counters; ``platform.move`` (skipped for
the null move); ``platform.scan`` from the agent's cell (after the null move too: a platform
may skip a scan that cannot add anything); the context of the new map and cell; the visit of
the cell the agent is now in. ``visits`` therefore counts, at each decision, the decisions
taken at each cell, this one included.

With a body clearance the episode also keeps ``trail``, where each leg walked started, and
when a cell turns out a trap (no feasible move but the null one) offers the move back along
the last leg (``policy.mapping.clearance.way_back``, the ``escape`` of that context).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from trailblaze.policy.explorers.base import AgentView
from trailblaze.policy.graph.paper import MapContext
from trailblaze.policy.mapping.actions import N_ACTIONS, NULL_ACTION
from trailblaze.policy.mapping.clearance import clear_moves, route, way_back
from trailblaze.policy.mapping.frontiers import WindowCounts
from trailblaze.policy.mapping.occupancy import OccupancyMap
from trailblaze.policy.mapping.safety_filter import filter_action

Cell = tuple[int, int]


class Platform(Protocol):
    """What a platform supplies to an ``Episode``."""

    def scan(self, episode: Episode) -> int:
        """Scan from ``episode.cell`` and fold it into ``episode.map``; returns n_d, the number
        of newly known cells."""

    def move(self, episode: Episode, action: int) -> Cell | None:
        """Carry out the (non-null) move ``action`` from ``episode.cell``; returns the cell the
        agent is in afterwards, or None when the episode ended during the move (a fall)."""

    def before_move(self, episode: Episode, a_pi: int, a_sigma: int) -> None:
        """Called after the filter, before the counters and the move (logging)."""


@dataclass(frozen=True, slots=True)
class StepResult:
    """What one decision step did."""

    a_pi: int
    a_sigma: int
    n_discovered: int
    """Cells the scan after the move newly knew (0 after an ended move)."""
    prev_context: MapContext
    """The context the decision was taken in."""
    ended: bool = False
    """The platform ended the episode during the move (no scan, no new context)."""

    @property
    def intervened(self) -> bool:
        return self.a_sigma != self.a_pi


class Episode:
    """The agent's map, cell and history, advanced one decision at a time on a platform.

    ``incremental``: keep one ``WindowCounts`` of ``map.state`` and update it from each
    scan's dirty box when the scan discovered cells, sharing per-map caches between contexts
    (``MapContext.build(..., reuse=)``). Exact when a scan that discovers nothing leaves the
    map as it was (the grid world); needs a map without body clearance. Otherwise each
    context is built afresh from ``map.nav_state()``, with the moves a body can walk
    (``policy.mapping.clearance``) when the map has a clearance.
    """

    def __init__(self, platform: Platform, k: int = 3, incremental: bool = False) -> None:
        self.platform = platform
        self.k = k
        self.incremental = incremental
        self.map: OccupancyMap | None = None
        self.cell: Cell | None = None
        """The agent's cell; None before ``reset``."""
        self.visits = np.zeros((0, 0), dtype=np.int32)
        self.steps = 0
        """Decisions taken."""
        self.interventions = 0
        """Decisions where the safety filter replaced a_pi."""
        self.n_discovered = 0
        """n_d of the latest scan."""
        self.idle = 0
        """Decisions in a row, up to now, in which neither the map nor the agent's cell
        changed (the agent is stuck when this grows while frontiers remain)."""
        self.map_idle = 0
        """Decisions in a row, up to now, whose scan found nothing new, wherever the agent
        walked (an agent pacing known cells while frontiers remain is stuck too)."""
        self.context: MapContext | None = None
        self.trail: list[Cell] = []
        """With a body clearance: the start cell of every leg walked to get here, the
        latest last (an escape walks back along it and pops it)."""
        self.escape: int | None = None
        """The escape move the current context offers (``way_back``), else None."""
        self.escapes = 0
        """Decisions that took the escape move."""
        self._counts: WindowCounts | None = None

    def reset(self, amap: OccupancyMap, cell: Cell) -> int:
        """Start an episode at ``cell`` on ``amap``: the first scan, the first visit, the first
        context. Returns the first scan's n_d."""
        if self.incremental and amap.clearance > 0:
            raise ValueError("incremental window counts need a map without body clearance")
        self.map = amap
        self.cell = (int(cell[0]), int(cell[1]))
        self.visits = np.zeros(amap.grid.shape, dtype=np.int32)
        self.steps = 0
        self.interventions = 0
        self.idle = self.map_idle = 0
        self.trail, self.escape, self.escapes = [], None, 0
        self.n_discovered = self.platform.scan(self)
        self.visits[self.cell] += 1
        self._counts = WindowCounts(amap.state, self.k) if self.incremental else None
        self.context = self._build(None)
        return self.n_discovered

    def view(self) -> AgentView:
        """What the explorer sees for the next decision."""
        return AgentView(self.map, self.cell, self.visits, self.steps, self.context)

    def step(self, a_pi: int) -> StepResult:
        """One decision with the proposed move ``a_pi`` (see the module docstring)."""
        prev = self.context
        a_sigma = filter_action(a_pi, prev.feasible)
        platform = self.platform
        platform.before_move(self, a_pi, a_sigma)
        self.steps += 1
        self.interventions += a_sigma != a_pi
        before = self.cell
        escaping = a_sigma == self.escape
        self.escapes += escaping
        if a_sigma != NULL_ACTION:  # the null move goes nowhere
            # The cells the platform walks through (the robot's ``move`` asks the same).
            legs = [before, *route(self.map, before, a_sigma)] if self.map.clearance > 0 else None
            cell = platform.move(self, a_sigma)
            if cell is None:
                return StepResult(a_pi, a_sigma, 0, prev, ended=True)
            self.cell = cell
            if legs is not None:
                self._retrace(legs, escaping)
        n_d = self.n_discovered = platform.scan(self)
        self.idle = 0 if (n_d or self.cell != before) else self.idle + 1
        self.map_idle = 0 if n_d else self.map_idle + 1
        if n_d and self._counts is not None:
            self._counts.update(self.map.state, self.map.dirty)
        self.context = self._build(prev)
        self.visits[self.cell] += 1
        return StepResult(a_pi, a_sigma, n_d, prev)

    def _retrace(self, legs: list[Cell], escaping: bool) -> None:
        """Update ``trail`` after a move that meant to walk through ``legs`` (start first)."""
        retrace(self.trail, self.cell, legs, escaping)

    def _build(self, prev: MapContext | None) -> MapContext:
        m = self.map
        self.escape = None
        if self._counts is not None:
            return MapContext.build(m.state, self.cell, self.k, self._counts, reuse=prev)
        ctx, self.escape = decision_context(m, self.cell, self.trail, self.k)
        return ctx


def retrace(trail: list[Cell], cell: Cell, legs: list[Cell], escaping: bool) -> None:
    """Update ``trail`` in place after a move that meant to walk through ``legs`` (start
    first) and ended in ``cell``; ``escaping``: the move was the escape (``way_back``)."""
    if escaping and trail and cell == trail[-1]:
        trail.pop()
    elif cell in legs:  # arrived, or stopped at a diagonal's corner
        trail.extend(legs[: legs.index(cell)])
    else:  # a walker timeout ended elsewhere: the way in is unknown
        trail.clear()


def decision_context(amap: OccupancyMap, cell: Cell, trail: list[Cell], k: int = 3
                     ) -> tuple[MapContext, int | None]:
    """(context, escape move or None) of a decision at ``cell`` on ``amap`` built afresh:
    from ``amap.nav_state()``, with the moves a body can walk when the map has a clearance,
    and in a trap the move back along ``trail`` (``way_back``). What ``Episode`` and the
    robot-side planner (``trailblaze.deploy``) both decide on."""
    if amap.clearance <= 0:
        return MapContext.build(amap.nav_state(), cell, k), None
    ctx = MapContext.build(amap.nav_state(), cell, k, move_ok=clear_moves(amap, cell))
    escape = None
    if not ctx.feasible[np.arange(N_ACTIONS) != NULL_ACTION].any():  # a trap
        escape = way_back(amap, cell, trail)
        if escape is not None:
            ctx.feasible[escape] = True
    return ctx, escape
