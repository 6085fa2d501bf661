"""LiDAR as sensors are: a blind zone, a scan that takes its time while the robot moves,
dropouts in runs of neighbouring beams, and a missing return never mapped free."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from trailblaze.policy.mapping.grid import GridSpec
from trailblaze.policy.mapping.occupancy import OccupancyMap, Scan, uniform_angles
from trailblaze.sim.cli import main
from trailblaze.sim.episode.streams import RunStreams
from trailblaze.sim.go1.model import place_robot
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.lidar import MujocoLidar
from trailblaze.sim.world.lidar_effects import clustered_dropout
from trailblaze.sim.world.spec import ArenaSpec

ROOM = ArenaSpec(size_m=(6.0, 6.0))  # a closed box of walls, nothing inside


@pytest.fixture(scope="module")
def room() -> tuple:
    arena = build_arena(ROOM, np.random.default_rng(0))
    model, data, info = build_world(arena, "legged", (3.0, 3.0), 0.0)
    return arena, model, data, info


def _at(room: tuple, x: float, t: float = 0.0) -> None:
    _, model, data, _ = room
    place_robot(model, data, x, 3.0, 0.3)
    data.time = t
    mujoco.mj_kinematics(model, data)


def _runs(mask: np.ndarray) -> np.ndarray:
    """Lengths of the runs of True in ``mask``."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)


def test_min_range_drops_close_returns_and_they_stay_unknown(room: tuple) -> None:
    _, model, _, info = room
    _at(room, 1.0)  # near the west wall: returns from 1 m, most farther than 1.2 m
    exact = MujocoLidar(model, 360, 5.0, info.lidar_site).scan(room[2])
    lid = MujocoLidar(model, 360, 5.0, info.lidar_site, min_range_m=1.2)
    scan = lid.scan(room[2])
    near = exact.ranges < 1.2
    assert near.any() and (~near & exact.hits).any()
    assert np.isnan(scan.ranges[near]).all()
    np.testing.assert_array_equal(scan.ranges[~near], exact.ranges[~near])
    fine = GridSpec(rows=24, cols=24, resolution=0.25)  # cell centres inside the blind wedge
    full, blind = OccupancyMap(fine, 5.0), OccupancyMap(fine, 5.0)
    full.integrate(exact)
    blind.integrate(scan)
    assert not (blind.free & ~full.free).any()
    assert np.count_nonzero(blind.free) < np.count_nonzero(full.free)
    with pytest.raises(ValueError, match="min_range_m"):
        MujocoLidar(model, 360, 5.0, info.lidar_site, min_range_m=5.0)


def test_a_rolling_scan_stamps_each_beam_and_a_moving_robot_skews_it(room: tuple) -> None:
    _, model, data, info = room
    dt = float(model.opt.timestep)
    lid = MujocoLidar(model, 360, 5.0, info.lidar_site, scan_period_s=0.1)
    still = MujocoLidar(model, 360, 5.0, info.lidar_site)
    for k in range(1, 40):  # standing: the rolling scan is the instantaneous one
        _at(room, 2.5, k * dt)
        lid.rolling.after_physics_step(data)
    np.testing.assert_array_equal(lid.scan(data).ranges, still.scan(data).ranges)
    for k in range(40, 80):  # walking +x at 1 m/s: 0.1 m over one turn of the head
        _at(room, 2.5 + (k - 40) * dt, k * dt)
        lid.rolling.after_physics_step(data)
    scan = lid.scan(data)
    t = lid.beam_times
    assert np.ptp(t) == pytest.approx(0.1, abs=2 * dt)  # one turn, beam by beam
    assert len(np.unique(t)) >= 20
    skew_m, skew_rad, age = lid.rolling.skew_at(float(data.time))
    assert skew_m == pytest.approx(0.1, abs=2 * dt) and skew_rad < 1e-9
    assert age == pytest.approx(0.1, abs=2 * dt)
    now = still.scan(data)  # every beam from where the robot is now
    old = t < t.max() - 0.05  # beams cast half a turn or more before the reading
    err = scan.ranges - now.ranges
    assert np.abs(err[old]).max() > 0.04  # measured from up to 0.1 m back, mapped from here
    assert np.abs(err[~old]).max() < np.abs(err[old]).max()
    with pytest.raises(ValueError, match="scan_period_s"):
        MujocoLidar(model, 360, 5.0, info.lidar_site, scan_period_s=-0.1)


def test_clustered_dropout_misses_in_runs_at_the_same_rate(room: tuple) -> None:
    rng = np.random.default_rng(3)
    runs = np.concatenate([clustered_dropout(400, 0.1, 6.0, rng) for _ in range(300)])
    alone = np.random.default_rng(3).random(runs.size) < 0.1
    assert runs.mean() == pytest.approx(0.1, abs=0.01)
    assert _runs(runs).mean() == pytest.approx(6.0, rel=0.1)
    assert _runs(runs).mean() > 4 * _runs(alone).mean()  # independent: 1 / 0.9 = 1.11
    _, model, data, info = room
    _at(room, 3.0)
    lid = MujocoLidar(model, 360, 5.0, info.lidar_site, dropout=0.1, dropout_run_beams=6.0,
                      dropout_rng=RunStreams(0).get("lidar_dropout"))
    dropped = np.concatenate([np.isnan(lid.scan(data).ranges) for _ in range(40)])
    assert dropped.mean() == pytest.approx(0.1, abs=0.02) and _runs(dropped).mean() > 3


def test_no_return_never_frees_a_cell() -> None:
    grid = GridSpec(rows=10, cols=10, resolution=0.5)
    n, centre = 360, np.array([2.5, 2.5])
    angles = uniform_angles(n)
    ranges = np.full(n, 2.0)
    gone = (angles > 0.5) & (angles < 1.5)  # a sector of missing returns (NaN)
    ranges[gone] = np.nan
    amap = OccupancyMap(grid, 5.0)
    amap.integrate(Scan(centre, angles, ranges, 5.0))
    ii, jj = np.nonzero(amap.free)
    d = np.arctan2((ii + 0.5) * 0.5 - 2.5, (jj + 0.5) * 0.5 - 2.5) % (2 * np.pi)
    assert amap.free.any() and not ((d > 0.5) & (d < 1.5)).any()


@pytest.mark.parametrize(("field", "needle"), [
    ("robot.lidar.min_range_m=6", "robot.lidar.min_range_m: 6.0 m must be below range_m"),
    ("robot.lidar.scan_period_s=2", "robot.lidar.scan_period_s: must be <= 1"),
    ("robot.lidar.dropout_run_beams=0.5", "dropout_run_beams: must be 0 or >= "),
    ("randomize.joint_offset_rad=0.5", "randomize.joint_offset_rad: must be <= 0.2"),
])
def test_a_bad_lidar_or_offset_value_exits_2_naming_the_field(
        field: str, needle: str, tmp_path: Path, one_line,
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run", "quick", "--set", field]) == 2
    one_line(needle)
