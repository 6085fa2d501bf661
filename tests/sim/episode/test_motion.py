"""What the robot did with its commands, in the summary: velocity tracking, arrival and
heading error, foot slip (which real slip raises), torque use, near misses, scan ages."""

from __future__ import annotations

import pytest

from trailblaze import contracts as C
from trailblaze.sim.episode.motion import NEAR_MISS_M, MotionWatch
from trailblaze.sim.episode.runner import run_scenario

KEYS = ("tracking_error_mps", "arrival_error_m", "heading_error_rad", "foot_slip_m",
        "torque_saturation_share", "peak_torque_share", "near_misses", "scan_age_s",
        "actuation")


def _run(quick_scenario, locomotion: str, **more: object) -> dict:
    sc = quick_scenario("frontier", locomotion, seed=1, decisions=3,
                        **{k.replace(".", "__"): v for k, v in more.items()})
    return run_scenario(sc, handle_signals=False).summary


def test_a_legged_run_reports_tracking_arrival_slip_and_torque(quick_scenario) -> None:
    s = _run(quick_scenario, "legged", **{"robot.latency_s": 0.1,
                                           "robot.localization.mode": "noisy"})
    assert all(k in s for k in KEYS) and C.problems(s, C.RunSummary) == []
    assert 0 < s["tracking_error_mps"]["median"] < 0.15
    assert s["tracking_error_mps"]["max"] >= s["tracking_error_mps"]["median"]
    assert 0 < s["arrival_error_m"]["median"] <= s["arrival_error_m"]["max"] < 0.3
    assert 0 <= s["heading_error_rad"]["max"] < 0.2
    assert 0 < s["peak_torque_share"] <= 1.0 + 1e-6
    assert 0 <= s["torque_saturation_share"] <= 1 and s["foot_slip_m"] > 0
    assert s["scan_age_s"]["median"] == pytest.approx(0.1, abs=0.021)
    assert s["actuation"] == {"latency_s": None, "pd_rate_hz": 250.0}


def test_ice_makes_the_feet_slip_more(quick_scenario) -> None:
    grip = _run(quick_scenario, "legged")
    ice = _run(quick_scenario, "legged", **{"randomize.friction": [0.15, 0.15]})
    assert ice["status"] != "fell" and grip["status"] != "fell"
    assert ice["foot_slip_m"] > 1.5 * grip["foot_slip_m"]


def test_a_planar_run_has_no_feet_or_motors(quick_scenario) -> None:
    s = _run(quick_scenario, "planar")
    assert s["foot_slip_m"] is None and s["peak_torque_share"] is None
    assert s["torque_saturation_share"] is None and s["scan_age_s"] is None
    assert s["arrival_error_m"]["max"] < 0.1 and C.problems(s, C.RunSummary) == []


def test_a_near_miss_is_a_close_move_without_a_touch() -> None:
    class _W:
        dt, yaw_ref = 0.02, 0.0

        def pose(self):
            return 0.0, 0.0, 0.0

    w = MotionWatch.__new__(MotionWatch)
    w.walker, w.arrival, w.heading, w.move_clearances, w.near_misses = _W(), [], [], [], 0
    for c in (0.5 * NEAR_MISS_M, 2 * NEAR_MISS_M, -0.01, None):
        w.move_ended(None, (0.0, 0.0), c)
    assert w.near_misses == 1 and w.move_clearances == [0.05, 0.2, -0.01]
