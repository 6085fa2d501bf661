"""The shared decision step: one Episode drives the grid world and the physics runner."""

from __future__ import annotations

import numpy as np

from trailblaze.policy.explorers.episode import Episode
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.mapping.actions import ACTIONS, NULL_ACTION, action_index
from trailblaze.policy.mapping.clearance import clear_moves, route
from trailblaze.policy.mapping.grid import OCCUPIED, GridSpec
from trailblaze.policy.mapping.occupancy import OccupancyMap, Scan, uniform_angles
from trailblaze.policy.mapping.safety_filter import feasible_actions, filter_action
from trailblaze.policy.mapping.worlds import WorldConfig


class _Recorded:
    """A platform on the grid env's world that records the hook order."""

    def __init__(self, env: GridExploreEnv, fall_at: int | None = None) -> None:
        self.env, self.calls, self.fall_at = env, [], fall_at

    def scan(self, ep: Episode) -> int:
        self.calls.append(("scan", ep.cell, ep.steps))
        return self.env.scan(ep)

    def before_move(self, ep: Episode, a_pi: int, a_sigma: int) -> None:
        self.calls.append(("before_move", ep.cell, ep.steps))

    def move(self, ep: Episode, action: int):
        self.calls.append(("move", ep.cell, ep.steps))
        if ep.steps == self.fall_at:
            return None
        di, dj = ACTIONS[action]
        return (ep.cell[0] + int(di), ep.cell[1] + int(dj))


def _env() -> GridExploreEnv:
    env = GridExploreEnv(world=WorldConfig(rows=12, cols=12, circles=4))
    env.reset(seed=3)
    return env


def test_hook_order_and_counters() -> None:
    env = _env()
    platform = _Recorded(env)
    ep = Episode(platform, incremental=True)
    env._scanned[:] = False
    ep.reset(env.map.copy(), env.cell)
    start = ep.cell
    assert platform.calls == [("scan", start, 0)] and ep.visits[start] == 1
    a = int(np.flatnonzero(ep.context.feasible & (np.arange(9) != NULL_ACTION))[0])
    res = ep.step(a)
    assert [c[0] for c in platform.calls[1:]] == ["before_move", "move", "scan"]
    assert platform.calls[1][2] == 0 and platform.calls[2][2] == 1  # counted before the move
    assert res.a_sigma == a and not res.intervened and ep.steps == 1
    assert ep.cell == (start[0] + int(ACTIONS[a][0]), start[1] + int(ACTIONS[a][1]))
    assert ep.visits[ep.cell] == 1 and ep.context.cell == ep.cell
    ep.step(NULL_ACTION)  # no move, still a scan (a platform may skip it)
    assert [c[0] for c in platform.calls[4:]] == ["before_move", "scan"]
    assert ep.visits[ep.cell] == 2 and ep.steps == 2


def test_ended_move_leaves_the_episode_where_it_was() -> None:
    env = _env()
    ep = Episode(_Recorded(env, fall_at=1), incremental=True)
    env._scanned[:] = False
    ep.reset(env.map.copy(), env.cell)
    a = int(np.flatnonzero(ep.context.feasible & (np.arange(9) != NULL_ACTION))[0])
    cell, ctx = ep.cell, ep.context
    res = ep.step(a)
    assert res.ended and ep.cell == cell and ep.context is ctx and ep.steps == 1


# Two cylinders of the nominal arena of seed 600 (x, y, r in metres; 1 m cells), between
# which the legged run of issue 14 ended stuck in cell (16, 20).
_SEED600 = ((17.9959, 18.9444, 2.4864), (22.8163, 13.9854, 2.6408))


def _cylinder_scan(origin: np.ndarray) -> Scan:
    """Exact ray-circle scan of ``_SEED600`` from ``origin``: 360 beams, 5 m (the nominal
    scenario's LiDAR)."""
    ang = uniform_angles(360)
    d = np.stack([np.cos(ang), np.sin(ang)], 1)
    t = np.full(len(ang), 5.0)
    for x, y, r in _SEED600:
        oc = origin - (x, y)
        b = d @ oc
        disc = b * b - (oc @ oc - r * r)
        hit = np.where(disc >= 0, -b - np.sqrt(np.maximum(disc, 0.0)), np.inf)
        t = np.minimum(t, np.where(hit > 0, hit, np.inf))
    return Scan(origin, ang, t, 5.0)


class _Cylinders:
    """A platform on a 50 x 50 grid among ``_SEED600``: scans from the cell centre into a
    map with the robot's footprint; a move walks the route's cells (``clearance.route``) and
    ends in the last."""

    def scan(self, ep: Episode) -> int:
        return ep.map.integrate(_cylinder_scan(ep.map.grid.cell_center(*ep.cell)))

    def before_move(self, ep: Episode, a_pi: int, a_sigma: int) -> None:
        pass

    def move(self, ep: Episode, action: int) -> tuple[int, int]:
        return route(ep.map, ep.cell, action)[-1]


def _cylinder_episode(start: tuple[int, int], seen_from: tuple[int, int] | None = None
                      ) -> Episode:
    """An episode starting at ``start``, on a map that already holds the scan from
    ``seen_from``."""
    amap = OccupancyMap(GridSpec(50, 50), 5.0, clearance=(0.40, 0.22))
    if seen_from is not None:
        amap.integrate(_cylinder_scan(amap.grid.cell_center(*seen_from)))
    ep = Episode(_Cylinders())
    ep.reset(amap, start)
    return ep


def test_a_cell_that_turns_out_a_trap_offers_the_way_back_it_was_walked_in() -> None:
    """Issue 14: from (16, 19) the body may step east into (16, 20) (hits inside the footprint
    where it stands are ignored, so it can leave), but (16, 19) reads blocked for navigation
    (its footprint box holds a hit of the north cylinder) and the scan from (16, 20) blocks
    every other exit: without the escape only the null move is feasible there, for ever."""
    east, west = action_index(0, 1), action_index(0, -1)
    ep = _cylinder_episode((16, 19))
    assert ep.context.feasible[east] and ep.map.nav_state()[16, 19] == OCCUPIED
    ep.step(east)
    assert ep.cell == (16, 20)
    grid_and_body = feasible_actions(ep.map.nav_state(), ep.cell) & clear_moves(ep.map, ep.cell)
    assert np.flatnonzero(grid_and_body).tolist() == [NULL_ACTION]  # the trap itself
    assert np.flatnonzero(ep.context.feasible).tolist() == [west, NULL_ACTION]
    assert ep.escape == west and ep.trail == [(16, 19)]
    assert filter_action(action_index(1, 0), ep.context.feasible) == west  # never the null move
    ep.step(west)
    assert ep.cell == (16, 19) and ep.trail == [] and ep.escapes == 1
    assert ep.escape is None and ep.context.feasible[east]


def test_no_escape_where_no_leg_was_walked_in() -> None:
    ep = _cylinder_episode((16, 20), seen_from=(16, 19))  # the same map, no leg walked in
    assert np.flatnonzero(ep.context.feasible).tolist() == [NULL_ACTION]
    assert ep.escape is None
