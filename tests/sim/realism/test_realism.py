"""Sensing realism in whole runs: odometry drift, seeds, latency, the knobs' validation."""

from __future__ import annotations

import math

import numpy as np

from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import (
    build_setting,
    decide,
    make_robot,
    run_scenario,
    start_episode,
)
from trailblaze.sim.episode.summary import RunState
from trailblaze.sim.go1.walker import Walker
from trailblaze.sim.realism.estimator import PoseEstimator
from trailblaze.sim.scenario.model import Localization
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.spec import ArenaSpec

NOISY = {"robot.lidar.noise_std_m": 0.02, "robot.lidar.dropout": 0.01,
         "robot.localization.mode": "odometry"}
SAME = ("coverage", "coverage_at_decision", "decisions", "distance_m", "pose_error_m",
        "false_free_cells", "final_cell", "interventions", "collisions", "sim_time_s")


def _run(make, seed: int = 0, decisions: int = 6, **more: object) -> dict:
    s = make("frontier", "planar", seed, decisions, **{k.replace(".", "__"): v
                                                        for k, v in more.items()})
    return run_scenario(s, handle_signals=False).summary


def _odometry_errors(seed: int) -> list[tuple[float, float]]:
    """(distance walked, pose error) after each leg of a 1 m square walked 3 times."""
    arena = build_arena(ArenaSpec(size_m=(8.0, 8.0)), np.random.default_rng(0))
    model, data, info = build_world(arena, "planar", (3.5, 3.5), 0.0)
    walker = Walker(model, data, "planar", prefix=info.prefix)
    walker.reset_controller()
    trunk = model.body(info.prefix + "trunk").id
    est = PoseEstimator(Localization(mode="odometry"), model, data, trunk, info.prefix,
                        np.random.default_rng(seed))
    walker.pose_source = est.pose
    out, walked = [], 0.0
    for xy in [(4.5, 3.5), (4.5, 4.5), (3.5, 4.5), (3.5, 3.5)] * 3:
        walked += walker.walk_to([xy], 15.0, est.update).distance_m
        e, t = est.pose(), est.truth()
        out.append((walked, math.hypot(e[0] - t[0], e[1] - t[1])))
    return out


def test_odometry_error_is_positive_and_grows_with_distance() -> None:
    runs = [_odometry_errors(seed) for seed in range(4)]
    near = np.mean([r[0][1] for r in runs])  # after ~1 m
    far = np.mean([r[-1][1] for r in runs])  # after ~12 m
    assert near > 0
    assert far > 2 * near
    assert runs[0][-1][0] > 10


def test_ground_truth_run_reports_zero_pose_error(quick_scenario) -> None:
    got = _run(quick_scenario)
    assert got["pose_error_m"] == {"median": 0.0, "max": 0.0}
    assert got["false_free_cells"] == 0


def test_same_seed_twice_identical_and_noise_changes_the_run(quick_scenario) -> None:
    a, b = _run(quick_scenario, **NOISY), _run(quick_scenario, **NOISY)
    assert {k: a[k] for k in SAME} == {k: b[k] for k in SAME}
    assert a["pose_error_m"]["max"] > 0
    plain = _run(quick_scenario)
    assert a["distance_m"] != plain["distance_m"]


def test_latency_is_the_configured_delay(quick_scenario) -> None:
    s = quick_scenario("frontier", "planar", 0, 4, robot__latency_s=0.1)
    arena, start, _, rng = build_setting(s, sensing=True)
    st = RunState(s, arena, start)
    robot = make_robot(st, None, None, rng)
    ep = start_episode(st, robot)
    for a in (1, 3, 5, 7):
        decide(st, robot, a)
    dt = robot.walker.dt
    assert len(st.scan_ages_s) == ep.steps + 1
    ages = np.array(st.scan_ages_s[1:])  # the first scan has no history yet
    assert (np.abs(ages - 0.1) <= dt + 1e-9).all(), ages


def test_negative_noise_std_is_exit_2_naming_the_field(tmp_path, capsys) -> None:
    code = main(["run", "quick", "--rrd", str(tmp_path / "r.rrd"),
                 "--set", "robot.lidar.noise_std_m=-1"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "robot.lidar.noise_std_m" in err[0] and ">= 0" in err[0], err


def test_noisy_estimate_has_the_configured_noise() -> None:
    arena = build_arena(ArenaSpec(size_m=(8.0, 8.0)), np.random.default_rng(0))
    model, data, info = build_world(arena, "planar", (3.5, 3.5), 0.0)
    trunk = model.body(info.prefix + "trunk").id
    est = PoseEstimator(Localization(mode="noisy", noise_std_m=0.05, yaw_noise_std_rad=0.01),
                        model, data, trunk, info.prefix, np.random.default_rng(3))
    truth = np.array(est.truth())
    err = np.array([est.pose() for _ in range(4000)]) - truth
    np.testing.assert_allclose(err.std(axis=0), [0.05, 0.05, 0.01], rtol=0.05)
    np.testing.assert_allclose(err.mean(axis=0), 0.0, atol=0.003)  # no drift without walking


def test_noisy_drift_grows_with_distance_and_moves_smoothly() -> None:
    arena = build_arena(ArenaSpec(size_m=(8.0, 8.0)), np.random.default_rng(0))
    model, data, info = build_world(arena, "planar", (3.5, 3.5), 0.0)
    trunk = model.body(info.prefix + "trunk").id
    cfg = Localization(mode="noisy", drift_m_per_m=0.1)
    ends, biggest = [], 0.0
    for seed in range(300):
        est = PoseEstimator(cfg, model, data, trunk, info.prefix, np.random.default_rng(seed))
        prev = est.bias.copy()
        for _ in range(4000):  # 4 m in 1 mm steps (a control step walks ~1 cm at 50 Hz)
            est._drift(0.001)
            biggest = max(biggest, float(np.abs(est.bias - prev).max()))
            prev = est.bias.copy()
        ends.append(est.bias.copy())
    # the random walk's spread after 4 m: 0.1 m per square-root metre -> 0.2 m per axis
    np.testing.assert_allclose(np.std(ends, axis=0), 0.2, rtol=0.12)
    # smooth: a 1 mm step moves the bias by 1/250 of a knot step (a fresh draw per step: ~3 mm)
    assert biggest < 0.1 * math.sqrt(0.25) * 5 * 0.001 / 0.25  # 5 sigma of a knot step, 1 mm
