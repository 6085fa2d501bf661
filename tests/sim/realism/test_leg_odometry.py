"""Leg odometry: the pose from the stance feet's kinematics tracks the robot on a gripping
floor and is corrupted when the feet slip (the velocimeter odometry cannot see slip)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import run_scenario

EXACT = {"robot.localization.gyro_noise_std_rad_s": 0.0,
         "robot.localization.gyro_bias_std_rad_s": 0.0,
         "robot.localization.encoder_noise_std_rad": 0.0}


def _drift(quick_scenario, mode: str, friction: float) -> dict:
    more = {"robot.localization.mode": mode, "randomize.friction": [friction, friction],
            **EXACT}
    sc = quick_scenario("frontier", "legged", seed=1, decisions=4,
                        **{k.replace(".", "__"): v for k, v in more.items()})
    s = run_scenario(sc, handle_signals=False).summary
    assert s["status"] != "fell", s["reason"]
    return s


def test_slip_corrupts_leg_odometry(quick_scenario) -> None:
    grip = _drift(quick_scenario, "leg_odometry", 1.0)
    ice = _drift(quick_scenario, "leg_odometry", 0.15)
    assert ice["foot_slip_m"] > 1.5 * grip["foot_slip_m"]
    assert grip["pose_drift_m_per_m"] < 0.15  # exact sensors: the kinematics alone
    assert ice["pose_drift_m_per_m"] > 1.3 * grip["pose_drift_m_per_m"]
    assert ice["pose_error_m"]["max"] > grip["pose_error_m"]["max"]


def test_leg_odometry_counts_the_whole_distance_on_a_gripping_floor(quick_scenario) -> None:
    """A straight 1.5 m walk, exact sensors, friction 1.0: the estimate's displacement is the
    true one within 4 % (dropping the steps at the trot's switch of diagonal pairs, where no
    foot stood at both control steps, had it ~12 % short)."""
    from trailblaze.sim.episode.runner import build_setting, make_robot
    from trailblaze.sim.episode.summary import RunState

    more = {"robot.localization.mode": "leg_odometry", "randomize.friction": [1.0, 1.0],
            **EXACT}
    sc = quick_scenario("frontier", "legged", seed=1,
                        **{k.replace(".", "__"): v for k, v in more.items()})
    arena, start, _ = build_setting(sc)
    robot = make_robot(RunState(sc, arena, start), None, None)
    w, est = robot.walker, robot.estimator
    assert w.stand(0.4, robot.on_step) == "ok"
    (x0, y0, _), (e0, f0, _) = est.truth(), est.pose()
    assert w.walk_to([(e0 + 1.5, f0)], 10.0, robot.on_step).status == "arrived"
    (x1, y1, _), (e1, f1, _) = est.truth(), est.pose()
    true_d, est_d = math.hypot(x1 - x0, y1 - y0), math.hypot(e1 - e0, f1 - f0)
    assert est_d == pytest.approx(true_d, rel=0.04), (est_d, true_d)


def test_leg_odometry_needs_legs(tmp_path: Path, one_line,
                                 monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run", "quick", "--locomotion", "planar", "--set",
                 "robot.localization.mode=leg_odometry"]) == 2
    one_line("robot.localization.mode: leg_odometry needs locomotion legged")
