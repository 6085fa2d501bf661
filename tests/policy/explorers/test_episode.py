"""The shared decision step: one Episode drives the grid world and the physics runner."""

from __future__ import annotations

import numpy as np

from trailblaze.policy.explorers.episode import Episode
from trailblaze.policy.learn.env import GridExploreEnv
from trailblaze.policy.mapping.actions import ACTIONS, NULL_ACTION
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
