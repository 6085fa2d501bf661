"""Actuation realism: the joint-target delay holds targets back by its latency (to the physics
step), a long delay really makes the walker fall, the new randomization fields are applied,
each from its own stream, and bad values exit 2 naming the field."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import build_setting, make_robot
from trailblaze.sim.episode.streams import RunStreams
from trailblaze.sim.episode.summary import RunState
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.realism.actuation import PD_RATE_HZ, ActuationDelay


def _robot(quick_scenario, seed: int = 0, **more: object):
    s = quick_scenario(seed=seed, locomotion="legged",
                       **{k.replace(".", "__"): v for k, v in more.items()})
    arena, start, _ = build_setting(s)
    st = RunState(s, arena, start)
    return st, make_robot(st, None, None)


def test_the_motor_pd_runs_every_physics_step() -> None:
    assert PD_RATE_HZ == pytest.approx(250.0)


def test_a_target_reaches_the_motors_latency_later(quick_scenario) -> None:
    st, robot = _robot(quick_scenario)
    m, d = robot.model, robot.data
    delay = ActuationDelay(0.018, m, d, "go1/")  # 4.5 steps of 4 ms: halves up, 0.02 s
    assert delay.latency_s == pytest.approx(0.02) and delay.steps == 5
    act = delay.act
    held = d.ctrl[act].copy()
    d.ctrl[act] = held + 0.1
    delay.command(d)
    np.testing.assert_allclose(d.ctrl[act], held)  # not yet
    t0 = float(d.time)
    for k in range(1, 7):
        mujoco.mj_step(m, d)
        delay.after_physics_step(d)
        due = float(d.time) - t0 >= 0.02 - 1e-9
        np.testing.assert_allclose(d.ctrl[act], held + 0.1 if due else held)
        assert due == (k >= 5)


def test_the_walker_sends_its_targets_through_the_delay(quick_scenario) -> None:
    st, robot = _robot(quick_scenario, **{"robot.actuation.latency_s": 0.03})
    assert robot.walker.actuation is st.actuation and st.actuation in robot.walker.physics_hooks
    assert st.actuation.latency_s == pytest.approx(0.032)  # 8 steps of 4 ms
    _, plain = _robot(quick_scenario)
    assert plain.walker.actuation is None


@pytest.mark.parametrize(("latency", "fell"), [(0.03, False), (0.15, True)])
def test_a_long_actuation_delay_makes_the_walker_fall(quick_scenario, latency: float,
                                                      fell: bool) -> None:
    """A straight 1.5 m walk: a Go1's 30 ms arrives, 150 ms (5x) falls."""
    _, robot = _robot(quick_scenario, **{"robot.actuation.latency_s": latency})
    w = robot.walker
    assert w.stand(0.4) == "ok"
    x, y, _ = w.pose()
    res = w.walk_to([(x + 1.5, y)], 8.0)
    assert (res.status == "fell") == fell, res.reason


def test_the_walker_knows_the_nominal_lag_not_the_draw(quick_scenario) -> None:
    _, plain = _robot(quick_scenario)
    _, lagged = _robot(quick_scenario, **{"robot.actuation.latency_s": 0.03})
    _, drawn = _robot(quick_scenario, **{"randomize.actuation_latency_s": [0.01, 0.05]})
    assert plain.walker.lag_s == 0.0 and lagged.walker.lag_s == pytest.approx(0.03)
    assert drawn.walker.lag_s == pytest.approx(0.03)


def test_the_lag_aware_gain_keeps_walking_where_the_full_gain_falls(quick_scenario) -> None:
    """A straight 1.5 m walk with 60 ms of lag: the walker built for the lag arrives; the same
    walker with the lag-free attitude gain (lag_s 0) rocks itself over."""
    for aware, status in ((True, "arrived"), (False, "fell")):
        _, robot = _robot(quick_scenario, **{"robot.actuation.latency_s": 0.06})
        w = robot.walker
        if not aware:
            w.lag_s = 0.0
        assert w.stand(0.4) == "ok"
        x, y, _ = w.pose()
        res = w.walk_to([(x + 1.5, y)], 8.0)
        assert res.status == status, (aware, res.reason)


def test_joint_dynamics_and_link_masses_are_drawn_and_applied(quick_scenario) -> None:
    st, robot = _robot(quick_scenario, 2, **{"randomize.joint_dynamics": [0.9, 1.1],
                                             "randomize.link_mass": [0.9, 1.1],
                                             "randomize.com_offset_m": 0.05,
                                             "randomize.actuation_latency_s": [0.01, 0.05]})
    _, plain = _robot(quick_scenario, 2)
    m, m0, drawn = robot.model, plain.model, st.randomized
    dofs = [m.joint("go1/" + n).dofadr[0] for n in C.JOINT_NAMES]
    np.testing.assert_allclose(m.dof_damping[dofs],
                               m0.dof_damping[dofs] * drawn["joint_damping_scale"], rtol=1e-3)
    np.testing.assert_allclose(m.dof_frictionloss[dofs],
                               m0.dof_frictionloss[dofs] * drawn["joint_frictionloss_scale"],
                               rtol=1e-3)
    assert all(0.9 <= v <= 1.1 for v in drawn["joint_damping_scale"] + drawn["link_mass_scale"])
    assert len(drawn["link_mass_scale"]) == 13  # the trunk and 12 leg links
    trunk = m.body("go1/" + C.TRUNK_BODY).id
    np.testing.assert_allclose(m.body_ipos[trunk] - m0.body_ipos[trunk], drawn["com_offset_m"],
                               atol=1e-5)
    assert 0.01 <= drawn["actuation_latency_s"] <= 0.05
    assert st.actuation.latency_s == pytest.approx(drawn["actuation_latency_s"], abs=0.0021)


def test_each_new_field_draws_from_its_own_stream(quick_scenario) -> None:
    one, _ = _robot(quick_scenario, 5, **{"randomize.joint_dynamics": [0.9, 1.1]})
    both, _ = _robot(quick_scenario, 5, **{"randomize.joint_dynamics": [0.9, 1.1],
                                           "randomize.link_mass": [0.9, 1.1],
                                           "randomize.friction": [0.4, 1.0]})
    assert both.randomized["joint_damping_scale"] == one.randomized["joint_damping_scale"]
    s5 = RunStreams(5)
    a, b = s5.field("link_mass").random(), s5.field("joint_dynamics").random()
    assert a != b and s5.field("link_mass").random() == a


@pytest.mark.parametrize(("field", "needle"), [
    ("robot.actuation.latency_s=0.5", "robot.actuation.latency_s: must be <= 0.2"),
    ("randomize.actuation_latency_s=[0.05, 0.01]",
     "randomize.actuation_latency_s: need min <= max"),
    ("randomize.joint_dynamics=[1.1, 0.9]", "randomize.joint_dynamics: need min <= max"),
    ("randomize.com_offset_m=0.5", "randomize.com_offset_m: must be <= 0.1"),
    ("randomize.push={velocity_mps: [1.0, 0.5]}", "randomize.push.velocity_mps: need min"),
])
def test_a_bad_actuation_value_exits_2_naming_the_field(
        field: str, needle: str, tmp_path: Path, one_line,
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run", "quick", "--set", field]) == 2
    one_line(needle)


def test_a_velocity_push_changes_the_trunk_velocity_at_once(quick_scenario) -> None:
    from trailblaze.sim.realism.randomize import Push, Pusher
    _, robot = _robot(quick_scenario)
    m, d = robot.model, robot.data
    p = Pusher(Push(interval_s=(0.1, 0.1), velocity_mps=(1.0, 1.0)), m,
               np.random.default_rng(0), "go1/")
    root = m.joint("go1/" + C.ROOT_JOINT).dofadr[0]
    while p.count == 0:
        v0 = d.qvel[root:root + 2].copy()
        mujoco.mj_step(m, d)
        v_before = d.qvel[root:root + 2].copy()
        p.after_physics_step(d)
    assert np.linalg.norm(d.qvel[root:root + 2] - v_before) == pytest.approx(1.0)
    assert p.last_dv_mps == pytest.approx(1.0) and np.linalg.norm(v0) < 0.2
