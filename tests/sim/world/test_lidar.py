"""Tests of the MuJoCo LiDAR: known ranges, misses, the robot stays invisible, map agreement."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN
from trailblaze.policy.mapping.grid_lidar import GridLidar
from trailblaze.policy.mapping.occupancy import OccupancyMap
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.model import place_robot
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.lidar import MujocoLidar, ring_sensor_ids
from trailblaze.sim.world.spec import (
    ArenaSpec,
    BoxField,
    CylinderField,
    ExplicitObstacle,
    Obstacles,
    Walls,
)

METHODS = ("multiray", "rangefinder")
# 16 x 12 m, one cylinder 3 m east of the start; west/north/south walls beyond 5 m.
KNOWN = ArenaSpec(size_m=(16.0, 12.0), obstacles=Obstacles(explicit=(
    ExplicitObstacle(shape="cylinder", center_m=(9.0, 5.5), radius_m=0.5),)))
START = (5.5, 5.5)


@pytest.fixture(scope="module", params=["planar", "legged"])
def known_world(request: pytest.FixtureRequest) -> tuple:
    arena = build_arena(KNOWN, np.random.default_rng(0))
    return (arena, *build_world(arena, request.param, START, 0.0, rangefinder_beams=360))


def _beam(scan, world_angle: float) -> int:
    d = np.angle(np.exp(1j * (np.asarray(scan.angles) - world_angle)))
    return int(np.argmin(np.abs(d)))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("yaw", [0.0, math.pi / 2, -2.0])
def test_beam_reads_known_cylinder_distance(known_world: tuple, method: str, yaw: float) -> None:
    arena, model, data, info = known_world
    lidar = MujocoLidar(model, 360, 5.0, info.lidar_site, method=method)
    x, y = START
    place_robot(model, data, x, y, yaw)
    scan = lidar.scan(data)
    origin = data.site(info.lidar_site).xpos
    np.testing.assert_allclose(scan.origin, origin[:2], atol=1e-12)
    cx, cy, r = arena.world.circles[0]
    expected = math.hypot(cx - origin[0], cy - origin[1]) - r
    k = _beam(scan, math.atan2(cy - origin[1], cx - origin[0]))
    assert scan.ranges[k] == pytest.approx(expected, abs=0.01)
    assert abs(scan.angles[1] - scan.angles[0] - 2 * math.pi / 360) < 1e-9
    assert _beam(scan, yaw) == 0  # beam 0 looks along the heading
    # Nothing else within 5 m: every other beam is a miss, reported as exactly max_range.
    hits = np.flatnonzero(scan.hits)
    assert set(hits) <= {(k + d) % 360 for d in range(-12, 13)}
    assert np.all(scan.ranges[~scan.hits] == 5.0)


@pytest.mark.parametrize("method", METHODS)
def test_beam_reads_wall_and_cutoff(known_world: tuple, method: str) -> None:
    _, model, data, info = known_world
    place_robot(model, data, 1.5, 5.5, 0.0)  # west wall inner face at x = 0
    scan = MujocoLidar(model, 360, 5.0, info.lidar_site, method=method).scan(data)
    assert scan.ranges[_beam(scan, math.pi)] == pytest.approx(1.5, abs=0.01)
    short = MujocoLidar(model, 360, 1.0, info.lidar_site).scan(data)
    assert short.ranges[_beam(short, math.pi)] == 1.0  # past the cutoff is a miss
    assert np.all(short.ranges == 1.0)


@pytest.mark.parametrize("mode", ["planar", "legged"])
@pytest.mark.parametrize("method", METHODS)
def test_rays_never_hit_the_robot(mode: str, method: str) -> None:
    empty = ArenaSpec(size_m=(20.0, 20.0), walls=Walls(enabled=False))
    arena = build_arena(empty, np.random.default_rng(0))
    model, data, info = build_world(arena, mode, (10.5, 10.5), 0.7, rangefinder_beams=720)
    lidar = MujocoLidar(model, 720, 5.0, info.lidar_site, method=method)
    robot = model.geom_group == C.ROBOT_GEOM_GROUP
    assert np.count_nonzero(robot) > 5
    for _ in range(3):
        for _ in range(25):
            mujoco.mj_step(model, data)
        scan = lidar.scan(data)
        assert not np.any(scan.hits), "a beam hit the robot or the floor"
        assert np.all(lidar.geomid == -1) if method == "multiray" else True


def test_rangefinders_are_parked_between_scans(known_world: tuple) -> None:
    _, model, data, info = known_world
    ids = ring_sensor_ids(model, info.lidar_site)
    assert len(ids) == 360
    assert np.all(model.sensor_needstage[ids] == mujoco.mjtStage.mjSTAGE_NONE)
    adr = model.sensor_adr[ids]
    imu = model.sensor(C.SENSOR_QUAT).adr[0]
    data.sensordata[adr] = -7.0
    data.sensordata[imu : imu + 4] = 0.0
    mujoco.mj_step(model, data)
    assert np.all(data.sensordata[adr] == -7.0)  # not evaluated by the step
    assert np.linalg.norm(data.sensordata[imu : imu + 4]) == pytest.approx(1.0)  # IMU works
    MujocoLidar(model, 360, 5.0, info.lidar_site, method="rangefinder").scan(data)
    assert np.all(data.sensordata[adr] != -7.0)
    assert np.all(model.sensor_needstage[ids] == mujoco.mjtStage.mjSTAGE_NONE)


def test_methods_agree_in_a_random_arena() -> None:
    spec = ArenaSpec(size_m=(20.0, 20.0), obstacles=Obstacles(
        cylinders=CylinderField(count=10),
        boxes=BoxField(count=3, half_extent_m=(0.25, 1.0), height_m=1.0)))
    arena = build_arena(spec, np.random.default_rng(5))
    model, data, info = build_world(arena, "planar", rangefinder_beams=360)
    ray = MujocoLidar(model, method="multiray")
    rf = MujocoLidar(model, method="rangefinder")
    rng = np.random.default_rng(1)
    free = np.argwhere(arena.world.largest_region())
    for i, j in free[rng.choice(len(free), 10, replace=False)]:
        x, y = arena.cell_center(i, j)
        place_robot(model, data, x, y, rng.uniform(-math.pi, math.pi))
        a, b = ray.scan(data), rf.scan(data)
        np.testing.assert_allclose(a.angles, b.angles, atol=1e-9)
        np.testing.assert_allclose(a.ranges, b.ranges, atol=1e-6)


def test_map_from_mujoco_scans_agrees_with_grid_world_map() -> None:
    """Scans from every free cell centre; >= 98 % agreement on cells both maps observed.

    The residual disagreement is the angular sampling of 1-degree beams: a cell whose centre
    lies inside an obstacle by less than the beam spacing can be passed by the beam nearest
    in angle (OccupancyMap's free rule), so MuJoCo marks it free. Check that this is the
    only kind of disagreement.
    """
    spec = ArenaSpec(size_m=(20.0, 20.0), obstacles=Obstacles(
        cylinders=CylinderField(count=8),
        boxes=BoxField(count=3, half_extent_m=(0.25, 1.0), height_m=1.0)))
    arena = build_arena(spec, np.random.default_rng(1))
    model, data, info = build_world(arena, "planar")
    lidar = MujocoLidar(model, 360, 5.0, info.lidar_site)
    grid_lidar = GridLidar(5.0, 360)
    mj_map = OccupancyMap(arena.grid, 5.0)
    grid_map = OccupancyMap(arena.grid, 5.0)
    for i, j in np.argwhere(arena.world.largest_region()):
        x, y = arena.cell_center(i, j)
        place_robot(model, data, x, y, 0.0)
        scan = lidar.scan(data)
        mj_map.integrate(scan)
        grid_map.integrate(grid_lidar.scan(arena.world.occupied, arena.grid, scan.origin))
    both = (mj_map.state != UNKNOWN) & (grid_map.state != UNKNOWN)
    agree = np.count_nonzero(both & (mj_map.state == grid_map.state)) / np.count_nonzero(both)
    assert agree >= 0.98, agree
    assert np.count_nonzero(both) > 0.8 * arena.world.n_free
    # Grid-world map equals the ground truth where observed; MuJoCo errs only as documented.
    truth = np.where(arena.world.occupied, OCCUPIED, FREE)
    seen = grid_map.state != UNKNOWN
    np.testing.assert_array_equal(grid_map.state[seen], truth[seen])
    bad = np.argwhere(both & (mj_map.state != grid_map.state))
    for i, j in bad:
        assert mj_map.state[i, j] == FREE and arena.world.occupied[i, j]
        p = arena.cell_center(i, j)
        c = arena.world.circles
        depth_c = c[:, 2] - np.hypot(c[:, 0] - p[0], c[:, 1] - p[1])
        b = arena.world.boxes
        depth_b = np.minimum(b[:, 2] - abs(b[:, 0] - p[0]), b[:, 3] - abs(b[:, 1] - p[1]))
        depth = np.concatenate([depth_c[depth_c >= 0], depth_b[depth_b >= 0]])
        assert depth.min() < 5.0 * math.pi / 360 + 1e-6  # within half a beam spacing at 5 m


def test_scan_integrates_like_the_grid_world(known_world: tuple) -> None:
    arena, model, data, info = known_world
    place_robot(model, data, *START, 0.0)
    m = OccupancyMap(arena.grid, 5.0)
    n = m.integrate(MujocoLidar(model).scan(data))
    assert n > 50
    assert m.state[5, 8] == OCCUPIED  # the cylinder's face at x = 8.5, y = 5.5
    assert m.state[5, 7] == FREE


def test_bad_arguments() -> None:
    arena = build_arena(KNOWN.model_copy(), np.random.default_rng(0))
    model, _, _ = build_world(arena, "planar")
    with pytest.raises(ValueError, match="rangefinder"):
        MujocoLidar(model, method="rangefinder")
    with pytest.raises(ValueError, match="site"):
        MujocoLidar(model, site="nope")
    with pytest.raises(ValueError):
        MujocoLidar(model, max_range=0.0)


@pytest.mark.parametrize("method", METHODS)
def test_pitched_trunk_reads_horizontal_range_and_ignores_the_floor(method: str) -> None:
    arena = build_arena(KNOWN, np.random.default_rng(0))
    model, data, info = build_world(arena, "legged", START, 0.0, rangefinder_beams=360)
    pitch = math.radians(5.0)  # nose down: forward beams of a body-fixed ring reach the floor
    root = model.joint(C.ROOT_JOINT)
    q = int(root.qposadr[0])
    data.qpos[q + 3 : q + 7] = [math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0]
    mujoco.mj_forward(model, data)
    scan = MujocoLidar(model, 360, 5.0, info.lidar_site, method=method).scan(data)
    origin = data.site(info.lidar_site).xpos
    expected = 9.0 - origin[0] - 0.5
    k = _beam(scan, 0.0)
    assert scan.ranges[k] == pytest.approx(expected, abs=0.01)
    hits = np.flatnonzero(scan.hits)
    assert set(hits) <= {(k + d) % 360 for d in range(-12, 13)}  # no floor hits
