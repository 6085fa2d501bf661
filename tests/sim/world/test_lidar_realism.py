"""LiDAR realism measured against its settings: range noise, dropout, quantization, tilt."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailblaze.policy.mapping.grid import FREE, OCCUPIED
from trailblaze.policy.mapping.occupancy import OccupancyMap, Scan, uniform_angles
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.model import place_robot
from trailblaze.sim.world.arena import FLOOR_GEOM_GROUP, build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.lidar import MujocoLidar
from trailblaze.sim.world.spec import ArenaSpec

# A closed 6 x 6 m box of walls, nothing inside: every beam from the centre hits a wall.
ROOM = ArenaSpec(size_m=(6.0, 6.0))
CENTRE = (3.0, 3.0)


@pytest.fixture(scope="module")
def room() -> tuple:
    arena = build_arena(ROOM, np.random.default_rng(0))
    model, data, info = build_world(arena, "legged", CENTRE, 0.0)
    return arena, model, data, info


def _scans(room: tuple, n: int, **noise: object) -> tuple[Scan, list[Scan]]:
    _, model, data, info = room
    place_robot(model, data, *CENTRE, 0.3)
    exact = MujocoLidar(model, 360, 5.0, info.lidar_site).scan(data)
    lid = MujocoLidar(model, 360, 5.0, info.lidar_site, rng=np.random.default_rng(7), **noise)
    return exact, [lid.scan(data) for _ in range(n)]


def test_range_noise_std_matches_setting(room: tuple) -> None:
    exact, scans = _scans(room, 20, noise_std_m=0.02)
    assert exact.hits.all()  # walls all around, within range
    err = np.concatenate([s.ranges - exact.ranges for s in scans])
    assert abs(err.mean()) < 0.002
    assert err.std() == pytest.approx(0.02, rel=0.05)  # 7200 beams: ~1 % sampling error


def test_dropout_fraction_matches_setting(room: tuple) -> None:
    _, scans = _scans(room, 20, dropout=0.1)
    dropped = np.concatenate([np.isnan(s.ranges) for s in scans])
    assert dropped.mean() == pytest.approx(0.1, abs=0.012)


def test_dropped_beams_never_mark_free(room: tuple) -> None:
    arena, *_ = room
    exact, (scan,) = _scans(room, 1, dropout=0.3)
    full, drop = OccupancyMap(arena.grid, 5.0), OccupancyMap(arena.grid, 5.0)
    full.integrate(exact)
    drop.integrate(scan)
    assert not (drop.free & ~full.free).any()  # a dropped beam proves nothing
    assert np.count_nonzero(drop.free) < np.count_nonzero(full.free)
    blank = OccupancyMap(arena.grid, 5.0)
    n = 360
    none = Scan(np.array(CENTRE), uniform_angles(n), np.full(n, np.nan), 5.0)
    assert blank.integrate(none) == 0 and not blank.free.any() and not blank.occupied.any()


def test_quantization_rounds_returns(room: tuple) -> None:
    _, (scan,) = _scans(room, 1, quantization_m=0.05)
    q = scan.ranges[scan.hits] / 0.05
    np.testing.assert_allclose(q, np.round(q), atol=1e-9)


def _pitch(model, data, pitch: float) -> None:
    place_robot(model, data, *CENTRE, 0.0)
    adr = model.joint(C.ROOT_JOINT).qposadr[0]
    data.qpos[adr + 3 : adr + 7] = [math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0]
    import mujoco

    mujoco.mj_forward(model, data)


@pytest.mark.parametrize("filter_m", [0.05, -1.0])
def test_tilted_scan_hits_floor_and_the_filter_keeps_it_off_the_map(room: tuple,
                                                                    filter_m: float) -> None:
    arena, model, data, info = room
    _pitch(model, data, 0.3)  # nose down 17 degrees: forward beams reach the floor
    lid = MujocoLidar(model, 360, 5.0, info.lidar_site, tilt_with_body=True,
                      geomgroups=(C.WORLD_GEOM_GROUP, FLOOR_GEOM_GROUP), floor_clearance=filter_m)
    scan = lid.scan(data)
    amap = OccupancyMap(arena.grid, 5.0)
    amap.integrate(scan)
    floor_cells = amap.occupied & ~arena.world.occupied  # inside the room: nothing there
    if filter_m > 0:
        assert not scan.returned[0]  # the forward beam's floor return was filtered out
        assert not floor_cells.any()
        assert (amap.state[~arena.world.occupied] != OCCUPIED).all()
        assert (amap.state == FREE).any()
    else:  # without the filter the floor would become an obstacle
        assert floor_cells.any()
