"""The scan matcher (robot.localization.scan_matching): real MuJoCo LiDAR scans of a box
arena, a known pose error put in, the correction that takes it out; bad matches refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailblaze.sim.go1.model import place_robot
from trailblaze.sim.realism.estimator import reframe
from trailblaze.sim.realism.scan_match import ScanMatcher, apply
from trailblaze.sim.scenario.loading import load_scenario, override, resolve_scenario
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.lidar import MujocoLidar
from trailblaze.sim.world.spec import ArenaSpec, ExplicitObstacle, Obstacles

# 6 x 5 m, four boxes as in the lab arena (no walls): the scene hardware_like matches in.
LAB = ArenaSpec(size_m=(6.0, 5.0), obstacles=Obstacles(explicit=tuple(
    ExplicitObstacle(shape="box", center_m=c, half_extent_m=(0.4, 0.4))
    for c in ((1.5, 1.5), (3.5, 1.5), (2.5, 3.5), (4.5, 3.5)))))


@pytest.fixture(scope="module")
def lab() -> tuple:
    arena = build_arena(LAB, np.random.default_rng(0))
    model, data, info = build_world(arena, "planar", (2.5, 2.5), 0.0)
    return model, data, MujocoLidar(model, 400, 2.12, info.lidar_site)


def _scan(lab: tuple, x: float, y: float, yaw: float):
    model, data, lidar = lab
    place_robot(model, data, x, y, yaw)
    return lidar.scan(data)


def _hits(scan) -> np.ndarray:
    return scan.points()[scan.hits]


@pytest.mark.parametrize("err", [(0.2, -0.1, 0.04), (-0.25, 0.15, -0.06), (0.1, 0.1, 0.0)])
def test_a_known_pose_error_is_taken_out(lab: tuple, err: tuple) -> None:
    m = ScanMatcher()
    first = _scan(lab, 2.5, 2.5, 0.0)
    m.add(_hits(first))
    m.add(_hits(_scan(lab, 2.5, 2.5, 1.0)))
    truth = (3.0, 2.5, 0.3)  # the robot walked 0.5 m east and turned
    est = (truth[0] + err[0], truth[1] + err[1], truth[2] + err[2])
    seen = reframe(_scan(lab, *truth), truth, est)  # the scan where the robot believes it is
    res = m.match(_hits(seen), seen.origin)
    assert res.accepted, res
    fixed = apply(res, np.array(est[:2]))
    assert math.hypot(fixed[0] - truth[0], fixed[1] - truth[1]) < 0.03
    assert abs(est[2] + res.dyaw - truth[2]) < 0.01
    # Without an error the match leaves the pose where it is.
    still = m.match(_hits(_scan(lab, *truth)), seen.origin)
    assert still.accepted and still.shift_m < 0.02 and abs(still.dyaw) < 0.005


def test_a_single_face_pins_only_its_normal() -> None:
    """One long box face in range and nothing else: an error across the face is taken out, an
    error along it is left where the odometry put it (the face cannot tell), not slid."""
    wall = ArenaSpec(size_m=(8.0, 6.0), obstacles=Obstacles(explicit=(
        ExplicitObstacle(shape="box", center_m=(4.0, 1.0), half_extent_m=(3.5, 0.3)),)))
    arena = build_arena(wall, np.random.default_rng(0))
    model, data, info = build_world(arena, "planar", (4.0, 2.5), 0.0)
    lab = (model, data, MujocoLidar(model, 400, 2.12, info.lidar_site))
    m = ScanMatcher()
    m.add(_hits(_scan(lab, 3.6, 2.5, 0.0)))
    truth = (4.0, 2.5, 0.0)
    est = (4.15, 2.62, 0.0)  # 0.15 m along the face (x), 0.12 m across it (y)
    seen = reframe(_scan(lab, *truth), truth, est)
    res = m.match(_hits(seen), seen.origin)
    assert res.accepted and res.dims < 3, res
    fixed = apply(res, np.array(est[:2]))
    assert abs(fixed[1] - truth[1]) < 0.02  # across: corrected
    assert abs(fixed[0] - est[0]) < 0.02  # along: left alone


def test_a_face_beside_a_few_corner_points_does_not_slide() -> None:
    """hardware_like seed 900's second scan (30 ms lag; kept in tests/data): the reference is
    one scan seeing a box corner, the new one a long face of that box. The face pins x only;
    solved in all three directions the few corner pairs slid the pose 0.18 m along the face
    (error 0.037 -> 0.176 m), which the map then kept."""
    from pathlib import Path

    d = np.load(Path(__file__).parents[2] / "data" / "scan_match_seed900.npz")
    before = math.hypot(*(d["est"][:2] - d["truth"][:2]))

    def error(**kw: float) -> tuple[float, int]:
        m = ScanMatcher(**kw)
        m.add(d["ref"])
        res = m.match(d["hits"], d["origin"])
        assert res.accepted
        return float(math.hypot(*(apply(res, d["est"][:2]) - d["truth"][:2]))), res.dims

    err, dims = error()
    assert dims == 1 and err <= before
    slid, dims = error(min_information=0.0, min_information_share=0.0)
    assert dims == 3 and slid > 3 * before


def test_a_scan_of_another_place_is_refused(lab: tuple) -> None:
    m = ScanMatcher()
    m.add(_hits(_scan(lab, 1.0, 3.5, 0.0)))  # the west part only
    far = _scan(lab, 5.3, 0.6, 0.0)  # the east corner: no surface in common
    res = m.match(_hits(far), far.origin)
    assert not res.accepted and res.reason


def test_a_too_large_correction_is_refused(lab: tuple) -> None:
    m = ScanMatcher(max_correction_m=0.1)
    m.add(_hits(_scan(lab, 2.5, 2.5, 0.0)))
    truth, est = (2.5, 2.5, 0.0), (2.75, 2.5, 0.0)
    seen = reframe(_scan(lab, *truth), truth, est)
    res = m.match(_hits(seen), seen.origin)
    assert not res.accepted and res.reason == "correction too large"
    assert res.shift_m == pytest.approx(0.25, abs=0.03)


def test_scan_matching_needs_an_odometry_estimate() -> None:
    s = load_scenario(resolve_scenario("lab_6x5"))
    with pytest.raises(Exception, match="scan_matching: true needs mode odometry"):
        override(s, {"robot.localization.scan_matching": True})
    ok = override(s, {"robot.localization.mode": "odometry",
                      "robot.localization.scan_matching": True})
    assert ok.robot.localization.scan_matching


def _lab_run(matching: bool) -> dict:
    """lab_6x5, planar, 20 decisions on a deliberately poor odometry (8 % scale error per
    axis, a 0.01 rad/s gyro bias): the same seed with and without the scan matcher."""
    from trailblaze.sim.episode.runner import run_scenario

    s = override(load_scenario(resolve_scenario("lab_6x5")), {
        "seed": 3, "locomotion": "planar", "explorer.name": "utility",
        "limits.max_decisions": 20, "robot.localization.mode": "odometry",
        "robot.localization.velocity_scale_std": 0.08,
        "robot.localization.gyro_bias_std_rad_s": 0.01,
        "robot.localization.scan_matching": matching})
    return run_scenario(s, rrd_path=None, handle_signals=False).summary


def test_a_run_with_scan_matching_keeps_its_pose_and_says_how() -> None:
    off, on = _lab_run(False), _lab_run(True)
    assert off["scan_matching"] is None
    sm = on["scan_matching"]
    assert sm["scans"] >= on["decisions"] and sm["accepted"] >= sm["scans"] // 2
    assert 0 <= sm["partial"] <= sm["accepted"]
    assert sm["correction_m"]["max"] <= 0.5 and set(sm["rejected"]) <= {
        "no reference yet", "too few hits", "too few pairs", "too few inliers",
        "correction too large", "degenerate"}
    assert on["pose_error_m"]["median"] < 0.5 * off["pose_error_m"]["median"], (on, off)
    assert on["pose_error_m"]["max"] < off["pose_error_m"]["max"]


def test_the_recording_has_each_correction(tmp_path) -> None:
    """A recorded run with the matcher: ``metrics/scan_match_correction_m`` on the timeline."""
    from trailblaze.sim.episode.runner import run_scenario
    from trailblaze.sim.recording.reader import read_recording

    s = override(load_scenario(resolve_scenario("lab_6x5")), {
        "seed": 3, "locomotion": "planar", "explorer.name": "utility",
        "limits.max_decisions": 4, "robot.localization.mode": "odometry",
        "robot.localization.scan_matching": True})
    rrd = tmp_path / "run.rrd"
    run_scenario(s, rrd_path=rrd, handle_signals=False)
    ent = "metrics/scan_match_correction_m"
    rec = read_recording(rrd, (ent,))
    t, _ = rec.times(ent)
    assert len(t) >= 4 and rec.summary["scan_matching"]["scans"] == len(t)


def test_leg_odometry_takes_the_corrections_too(quick_scenario) -> None:
    """Legged, leg odometry with the matcher: the corrections reach the estimate the walker
    steers by without a jump in the legs' next step (the run walks on, no fall)."""
    from trailblaze.sim.episode.runner import run_scenario

    sc = quick_scenario("frontier", "legged", seed=1, decisions=4,
                        robot__localization__mode="leg_odometry",
                        robot__localization__scan_matching=True)
    s = run_scenario(sc, handle_signals=False).summary
    assert s["status"] != "fell", s["reason"]
    sm = s["scan_matching"]
    assert sm["scans"] >= s["decisions"] and sm["accepted"] >= 1
    assert s["pose_error_m"]["max"] < 0.3
