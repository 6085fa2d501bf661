"""Domain randomization: the drawn values are applied to the model, repeat per seed, differ
across seeds, pushes really push, and bad values exit 2 naming the field."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import build_setting, make_robot
from trailblaze.sim.episode.streams import RunStreams
from trailblaze.sim.episode.summary import RunState
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.walker import Walker
from trailblaze.sim.realism.randomize import Push, Pusher, Randomize, apply_randomization

FULL = {"randomize.payload_kg": [0.0, 2.0], "randomize.friction": [0.5, 1.0],
        "randomize.motor_strength": [0.8, 1.0], "randomize.pd_gain_spread": 0.1,
        "randomize.lidar_offset_m": 0.02}


def _robot(quick_scenario, seed: int, **more: object):
    s = quick_scenario(seed=seed, locomotion="legged", **{k.replace(".", "__"): v
                                                          for k, v in {**FULL, **more}.items()})
    arena, start, _ = build_setting(s)
    st = RunState(s, arena, start)
    return st, make_robot(st, None, None)


def test_the_draws_are_applied_and_repeat_per_seed(quick_scenario) -> None:
    st, robot = _robot(quick_scenario, 3)
    _, plain = _robot(quick_scenario, 3, **dict.fromkeys(FULL))
    m, m0, drawn = robot.model, plain.model, st.randomized
    trunk = m.body("go1/" + C.TRUNK_BODY).id
    assert 0.0 <= drawn["payload_kg"] <= 2.0 and 0.5 <= drawn["friction"] <= 1.0
    assert m.body_mass[trunk] == pytest.approx(m0.body_mass[trunk] + drawn["payload_kg"], 1e-3)
    assert m.geom_friction[m.geom("go1/FL_foot").id, 0] == pytest.approx(drawn["friction"], 1e-3)
    acts = [m.actuator("go1/" + n).id for n in C.ACTUATOR_NAMES]
    nominal = np.array([C.TORQUE_LIMITS[k] for k in C.JOINT_KINDS] * 4)
    np.testing.assert_allclose(m.actuator_forcerange[acts, 1],
                               nominal * np.array(drawn["motor_strength"]), rtol=1e-3)
    np.testing.assert_allclose(m.actuator_gainprm[acts, 0], 60.0 * np.array(drawn["pd_gain_scale"]),
                               rtol=1e-3)
    site = robot.site
    np.testing.assert_allclose(m.site_pos[site] - m0.site_pos[site], drawn["lidar_offset_m"],
                               atol=1e-5)
    again, _ = _robot(quick_scenario, 3)
    other, _ = _robot(quick_scenario, 4)
    assert again.randomized == drawn and other.randomized != drawn
    # The controller keeps the nominal mass of its gravity feed-forward.
    assert robot.walker.mass == pytest.approx(plain.walker.mass)


def test_off_by_default_draws_nothing(quick_scenario) -> None:
    s = quick_scenario(locomotion="legged")
    assert not s.randomize.active
    arena, start, _ = build_setting(s)
    st = RunState(s, arena, start)
    make_robot(st, None, None)
    assert st.randomized == {} and st.pusher is None


def test_a_push_moves_a_standing_robot(quick_scenario) -> None:
    drift = {}
    for push in (False, True):
        st, robot = _robot(quick_scenario, 0)
        w: Walker = robot.walker
        if push:
            p = Pusher(Push(interval_s=(0.3, 0.31), force_n=(120.0, 120.0)), robot.model,
                       RunStreams(0).get("push"), "go1/")
            w.physics_hooks.append(p)
        x0 = robot.data.xpos[robot.trunk, :2].copy()
        w.stand(0.8)
        drift[push] = float(np.linalg.norm(robot.data.xpos[robot.trunk, :2] - x0))
    assert drift[True] > drift[False] + 0.01


def test_apply_needs_nothing_when_nothing_is_set(quick_scenario) -> None:
    st, robot = _robot(quick_scenario, 0)
    assert apply_randomization(Randomize(), robot.model, np.random.default_rng(0), "go1/",
                               robot.site) == {}


@pytest.mark.parametrize(("field", "needle"), [
    ("randomize.payload_kg=[0, 20]", "randomize.payload_kg.1: must be <= 10"),
    ("randomize.friction=[1.0, 0.5]", "randomize.friction: need min <= max"),
    ("randomize.pd_gain_spread=0.9", "randomize.pd_gain_spread: must be <= 0.5"),
    ("randomize.push={force_n: [-1, 2]}", "randomize.push.force_n.0: must be >= 0"),
])
def test_a_bad_randomize_value_exits_2_naming_the_field(
        field: str, needle: str, tmp_path: Path, one_line,
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run", "quick", "--set", field]) == 2
    one_line(needle)
