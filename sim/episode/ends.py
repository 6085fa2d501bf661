"""How a physics run ends before its next decision (``finished``): the target reached, nothing
reachable left to explore (``explored``), a budget spent, or no progress while a reachable
frontier remains (``stuck``, with the pattern named: standing still, pacing between two
cells, circling a few, wandering known cells). docs/DESIGN.md, "Statuses". ``st`` is the
run's ``summary.RunState`` (not imported: the summary imports this module)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from scipy import ndimage

from trailblaze.policy.explorers.classical import bfs_distance, descend
from trailblaze.policy.explorers.episode import Episode
from trailblaze.policy.mapping.actions import ACTIONS, NULL_ACTION, action_index
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN
from trailblaze.sim.scenario.loading import Scenario


def pacing_window(scenario: Scenario, shape: tuple[int, int]) -> int:
    """``limits.pacing_decisions``, with None scaled to the arena: half its cell count,
    between 10 and 100 (a 30-cell lab arena: 15; the 50 x 50 forest: 100)."""
    w = scenario.limits.pacing_decisions
    return int(w) if w is not None else max(10, min(100, shape[0] * shape[1] // 2))


def reachable_frontiers(ep: Episode, count: bool = False) -> int:
    """Frontier cells the robot has not scanned from that it can still walk to (the nearest
    frontier planner's targets: the safety filter's move rules, body clearance included).
    Without ``count``: 1 if there is one, else 0 (the search stops at the robot's cell)."""
    ctx = ep.context
    targets = ctx.frontier & (ep.visits == 0)
    if not targets.any():
        return 0
    free, edges = ctx.state == FREE, ep.view().edges
    dist = bfs_distance(free, targets, ep.cell, edges)
    if descend(dist, ep.cell, ctx.feasible) is None and dist[ep.cell] < 0:
        return 0
    if not count:
        return 1
    # From the robot: its cell, or the cells its feasible moves reach (with body clearance
    # its own cell can read blocked while the filter still lets it leave).
    src = np.zeros_like(free)
    if free[ep.cell]:
        src[ep.cell] = True
    else:
        for a in np.flatnonzero(ctx.feasible):
            i, j = ep.cell[0] + ACTIONS[a][0], ep.cell[1] + ACTIONS[a][1]
            if 0 <= i < free.shape[0] and 0 <= j < free.shape[1] and free[i, j]:
                src[i, j] = True
    return int(np.count_nonzero(targets & (bfs_distance(free, src, None, edges) >= 0)))


def map_can_be_wrong(scenario: Scenario) -> bool:
    """Whether a scan can put a hit in a free cell: noisy or dropped ranges, or a pose that is
    estimated rather than the simulator's (what turns on the second look, ``second_look``)."""
    lidar = scenario.robot.lidar
    return (lidar.noise_std_m > 0 or lidar.dropout > 0
            or scenario.robot.localization.mode != "ground_truth")


_EIGHT = np.ones((3, 3), dtype=bool)
_AXIAL = ndimage.generate_binary_structure(2, 1)


def _near(mask: np.ndarray) -> np.ndarray:
    """Cells with a ``mask`` cell among their 8 neighbours (or themselves)."""
    return ndimage.binary_dilation(mask, _EIGHT)


def second_look(ep: Episode) -> bool:
    """When no frontier is left to walk to: make free cells beside a cell the map may hold
    wrongly occupied targets (frontier cells not yet scanned from) for this decision, so the
    robot scans once from beside it. A hit off by the range noise or the pose error at an
    obstacle's edge can mark a free cell occupied before any beam saw its centre (free
    evidence wins over a hit, so a scan that sees the centre frees it). Two kinds are looked
    at again:

    * a blocked cell that borders an unknown one: it hides the unknown cells behind it, and
      no frontier is left next to them; its free 8-neighbours become targets;
    * a mapped-occupied cell none of whose four axial neighbours the robot has scanned from
      (it was only seen from afar, where its centre lay out of range or behind an obstacle's
      corner, hardware_like seeds 107, 108 and 119 of the 30 ms lag sweep): its free axial
      neighbours become targets. A true obstacle stays occupied; a phantom is freed and
      counts for coverage.

    Each such cell is a target until the robot has scanned from it once, so the run still
    ends. True when a target was added."""
    ctx = ep.context
    nav = ctx.state
    free = nav == FREE
    hiding = (nav == OCCUPIED) & _near(nav == UNKNOWN)
    extra = free & _near(hiding)
    unlooked = (ep.map.state == OCCUPIED) & ~ndimage.binary_dilation(ep.visits > 0, _AXIAL)
    extra |= free & ndimage.binary_dilation(unlooked, _AXIAL)
    extra &= (ep.visits == 0) & ~ctx.frontier
    if not extra.any():
        return False
    frontier = ctx.frontier | extra
    cells = np.argwhere(frontier).astype(ctx.frontier_cells.dtype)
    ep.context = dataclasses.replace(ctx, frontier=frontier, frontier_cells=cells, cache={})
    return True


def way_out(ep: Episode) -> bool:
    """When the robot stands in a pocket the map now closes: make the move back along the
    legs it walked in by the only one feasible (the escape, as
    ``policy.mapping.clearance.way_back`` offers in a trap), one leg per decision until it
    stands where a frontier is reachable again.

    A leg is allowed on the map of its decision; the scans at its end can add hits that
    close every way out of the cells it reached (hardware_like seed 117 of the 30 ms lag
    sweep: a diagonal into a cell whose only ways out then read too tight for the body,
    frontiers left outside, ``explored`` at 0.962). The robot has just walked that leg the
    other way, so its reverse skips the body checks, axial or diagonal. Only when no
    frontier cell still to scan from is reachable from the robot's cell while one is from a
    cell a few legs back (``_TRAIL_LOOKBACK``). True when the move was offered."""
    if ep.escape is not None or not ep.trail or ep.map is None or ep.map.clearance <= 0:
        return False
    ctx, cell = ep.context, ep.cell
    targets = ctx.frontier & (ep.visits == 0)
    if not targets.any():
        return False
    dist = bfs_distance(ctx.state == FREE, targets, None, ep.view().edges)
    if dist[cell] >= 0 or descend(dist, cell, ctx.feasible) is not None:
        return False
    # Back along the trail, entry by entry, to the first cell that reaches a target: the
    # legs walked in, each a neighbour of the next (one walked leg may have closed behind
    # the robot, so it can take several escapes).
    cur, first = cell, None
    for k in range(len(ep.trail) - 1, max(-1, len(ep.trail) - 1 - _TRAIL_LOOKBACK), -1):
        back = ep.trail[k]
        if back == cur:
            continue
        if max(abs(back[0] - cur[0]), abs(back[1] - cur[1])) != 1 or ep.map.state[back] != FREE:
            return False
        if first is None:
            first = k
        if dist[back] >= 0:
            break
        cur = back
    else:
        return False
    back = ep.trail[first]
    del ep.trail[first + 1:]  # the escape pops ``back`` when the robot arrives there
    a = action_index(back[0] - cell[0], back[1] - cell[1])
    # The only move besides standing still; the runner makes it (``RunState.way_out_move``).
    feasible = np.zeros_like(ctx.feasible)
    feasible[a] = feasible[NULL_ACTION] = True
    ep.context = dataclasses.replace(ctx, feasible=feasible, cache={})
    ep.escape = a
    return True


_TRAIL_LOOKBACK = 8
"""Trail entries ``way_out`` looks back over (a diagonal adds two, a leg one)."""


def _look_again(st: Any, ep: Episode) -> bool:
    """A map that can be wrong gets the second look and the way out of a pocket before the
    run ends ``explored``; True when a frontier is reachable after them."""
    added = second_look(ep)
    if way_out(ep):  # the robot walks out first; the frontiers lie beyond the pocket
        st.way_out_move = ep.escape
        return True
    return added and bool(reachable_frontiers(ep))


def _cells_text(cells: list[tuple[int, int]]) -> str:
    return ", ".join(str(list(c)) for c in cells)


def _pattern(st: Any, idle: int) -> tuple[str, str, int] | None:
    """(kind, words, distinct cells) of the last ``idle`` moves when they kept to a few
    cells (at most a third as many as moves), else None."""
    window = st.cells[-(idle + 1):]
    distinct = list(dict.fromkeys(window))
    n = len(distinct)
    if n > max(1, idle // 3):
        return None
    if n == 1:
        return "still", f"standing still in cell {list(distinct[0])}", 1
    if n == 2:
        return "pacing", f"pacing between 2 cells ({_cells_text(distinct)})", 2
    shown = _cells_text(distinct[:6]) + (", ..." if n > 6 else "")
    return "circling", f"circling among {n} cells ({shown})", n


def finished(st: Any) -> bool:
    """Whether the run ends before the next decision: the target coverage reached, nothing
    reachable left to explore, a decision / sim-time budget spent or the robot stuck
    (``st.status`` and ``st.reason`` then say which)."""
    lim = st.scenario.limits
    st.way_out_move = None
    if st.coverage >= lim.target_coverage:
        st.end("target_reached", f"coverage >= {lim.target_coverage}")
        return True
    ep = st.episode
    if (ep is not None and ep.map is not None and not reachable_frontiers(ep)
            and not (map_can_be_wrong(st.scenario) and _look_again(st, ep))):
        unknown = int(np.count_nonzero(ep.map.state == UNKNOWN))
        st.end("explored", f"no reachable frontier left: every frontier cell the robot can walk "
               f"to was scanned from; coverage {st.coverage:.3f}, {unknown} cells still "
               "unknown are out of its reach or sight")
        return True
    if st.decisions >= lim.max_decisions:
        st.end("budget_spent", f"{lim.max_decisions} decisions")
        return True
    if st.sim_time_s >= lim.max_sim_time_s:
        st.end("budget_spent", f"{lim.max_sim_time_s} s sim time")
        return True
    if ep is None:
        return False
    still = bool(lim.stuck_decisions) and ep.idle >= lim.stuck_decisions
    wander = bool(lim.stuck_map_decisions) and ep.map_idle >= lim.stuck_map_decisions
    window = pacing_window(st.scenario, ep.map.state.shape)
    pattern = (_pattern(st, ep.map_idle) if window and ep.map_idle >= window else None)
    if still or wander or pattern is not None:
        if pattern is not None:
            kind, what, _ = pattern
            idle = ep.map_idle
            what += " without any scan finding a new cell"
        elif still:
            kind, idle = "still", ep.idle
            what = f"standing still in cell {list(ep.cell)}: no move changed the map or the cell"
        else:
            kind, idle = "wandering", ep.map_idle
            what = "no scan found anything new (the robot paced known cells)"
        left = reachable_frontiers(ep, count=True)
        st.end("stuck", f"{what} for {idle} decisions, at cell {list(ep.cell)}, {left} "
               "reachable frontier cells left")
        xy = st.arena.grid.cell_center(*ep.cell)
        cells = len(dict.fromkeys(st.cells[-(idle + 1):]))
        st.stuck_at = {"cell": list(ep.cell), "position_m": [round(float(v), 3) for v in xy],
                       "decision": st.decisions, "idle_decisions": idle,
                       "frontier_cells": left, "kind": kind, "cells": cells}
        st.stuck_cell = ep.cell
        return True
    return False
