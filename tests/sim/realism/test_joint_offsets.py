"""Joint encoder offsets the controller does not know about: drawn per joint from their own
stream, seen by the motor PD and by every joint reading, validated (test_lidar_timing)."""

from __future__ import annotations

import mujoco
import numpy as np

from trailblaze.sim.episode.runner import build_setting, make_robot
from trailblaze.sim.episode.streams import REALISM, TRACKING, RunStreams
from trailblaze.sim.episode.summary import RunState
from trailblaze.sim.go1 import constants as C


def _robot(quick_scenario, seed: int = 0, **more: object):
    s = quick_scenario(seed=seed, locomotion="legged",
                       **{k.replace(".", "__"): v for k, v in more.items()})
    arena, start, _ = build_setting(s)
    st = RunState(s, arena, start)
    return st, make_robot(st, None, None)


def test_the_motor_pd_and_the_controller_see_the_joint_at_q_plus_its_offset(
        quick_scenario) -> None:
    st, robot = _robot(quick_scenario, 3, **{"randomize.joint_offset_rad": 0.02})
    off = np.array(st.randomized["joint_offset_rad"])
    assert off.shape == (12,) and np.abs(off).max() <= 0.02 and np.abs(off).min() > 0
    m, d = robot.model, robot.data
    acts = [m.actuator("go1/" + n).id for n in C.ACTUATOR_NAMES]
    qadr = [m.joint("go1/" + n).qposadr[0] for n in C.JOINT_NAMES]
    kp = -m.actuator_biasprm[acts, 1]
    d.qvel[:] = 0.0
    d.ctrl[acts] = d.qpos[qadr]  # a target at the true joint angle
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.actuator_force[acts], -kp * off, atol=float(kp.max()) * 1e-5)
    _, qpos = robot.walker.sensor_noise(d)  # what the controller reads
    np.testing.assert_allclose(qpos[qadr] - d.qpos[qadr], off, atol=1e-5)


def test_joint_offsets_draw_from_their_own_stream(quick_scenario) -> None:
    one, _ = _robot(quick_scenario, 5, **{"randomize.joint_offset_rad": 0.02})
    both, _ = _robot(quick_scenario, 5, **{"randomize.joint_offset_rad": 0.02,
                                           "randomize.link_mass": [0.9, 1.1],
                                           "randomize.motor_strength": [0.9, 1.1]})
    assert both.randomized["joint_offset_rad"] == one.randomized["joint_offset_rad"]
    mass, _ = _robot(quick_scenario, 5, **{"randomize.link_mass": [0.9, 1.1]})
    assert both.randomized["link_mass_scale"] == mass.randomized["link_mass_scale"]
    child = np.random.SeedSequence(5).spawn(REALISM + 1)[REALISM]
    tracking = np.random.default_rng(child.spawn(TRACKING + 1)[TRACKING]).random()
    streams = RunStreams(5)
    offsets = streams.field("joint_offset_rad").random()
    assert streams.get("tracking").random() == tracking != offsets
