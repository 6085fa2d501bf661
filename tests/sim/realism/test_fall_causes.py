"""Fall causes told apart: a walker undone by actuation lag is ``unstable`` (not the slip
that follows), one on ice ``slip`` (though it tilts too); both real falls on a corner walk."""

from __future__ import annotations

import pytest

from trailblaze.sim.episode import runner as R
from trailblaze.sim.episode.summary import RunState
from trailblaze.sim.realism.falls import CAUSES


def _walk_until_fall(quick_scenario, **more: object) -> dict:
    sc = quick_scenario("frontier", "legged", seed=1, decisions=1,
                        **{k.replace(".", "__"): v for k, v in more.items()})
    arena, start, _, rng_sensing = R.build_setting(sc, sensing=True)
    st = RunState(sc, arena, start)
    robot = R.make_robot(st, None, None, rng_sensing)
    w = robot.walker
    w.lag_s = 0.0  # lag-free gains: the lag-aware walker falls here by a wall touch or a trip
    assert w.stand(0.4, robot.on_step) == "ok"
    x, y, _ = w.pose()
    res = w.walk_to([(x + 0.6, y), (x + 0.6, y + 0.6)], 8.0, robot.on_step)  # a corner
    assert res.status == "fell", res.reason
    return st.fall_watch.explain(float(robot.data.time), res.reason, robot.monitor.events, None)


@pytest.mark.parametrize(("more", "cause"), [
    ({"robot.actuation.latency_s": 0.15}, "unstable"),
    ({"randomize.friction": [0.02, 0.02]}, "slip"),
])
def test_a_lag_fall_and_a_slip_fall_get_their_own_causes(quick_scenario, more: dict,
                                                         cause: str) -> None:
    f = _walk_until_fall(quick_scenario, **more)
    assert f["cause"] == cause and cause in CAUSES, f["detail"]
    if cause == "unstable":
        assert f["evidence"]["unstable"]["tilt_rad"] >= 0.25
    else:
        assert f["evidence"]["max_slip_m_s"] > 0.5  # sliding began before the tilt
