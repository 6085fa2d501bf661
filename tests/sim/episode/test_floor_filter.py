"""The tilted LiDAR's floor filter on a slope: it measures from the plane under the feet (the
robot's own estimate), so the rising ground ahead is no obstacle; from z = 0 it would be."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from trailblaze.resources import shipped_scenarios
from trailblaze.sim.episode.runner import build_setting, make_robot, start_episode
from trailblaze.sim.episode.summary import RunState
from trailblaze.sim.scenario.loading import load_scenario, override
from trailblaze.sim.world.terrain import FLOOR_GEOM_GROUP

ANGLE_DEG = 15.0


@pytest.fixture(scope="module")
def standing() -> tuple:
    """A legged robot stood at the centre of an empty 16 x 16 m arena on a 15-degree slope,
    its LiDAR tilting with the trunk and reaching 8 m (the uphill beams meet the ground)."""
    s = override(load_scenario(shipped_scenarios()["realism/rough"]), {
        "arena.size_m": [16.0, 16.0], "arena.obstacles.cylinders.count": 0,
        "arena.obstacles.boxes.count": 0, "arena.terrain.kind": "slope",
        "arena.terrain.angle_deg": ANGLE_DEG, "robot.lidar.range_m": 8.0,
        "robot.lidar.tilt_with_body": True, "start": [8, 8]})
    arena, start, _, rng = build_setting(s, sensing=True)
    st = RunState(s, arena, start)
    robot = make_robot(st, None, None, rng)
    ep = start_episode(st, robot)
    assert ep is not None and robot.support is not None
    return arena, robot, ep


def test_the_support_plane_is_the_slope(standing: tuple) -> None:
    arena, robot, _ = standing
    a, b, c = robot.support.coefficients()
    assert b == pytest.approx(math.tan(math.radians(ANGLE_DEG)), rel=0.05)
    assert abs(c) < 0.01
    x, y = robot.data.xpos[robot.trunk][:2]
    assert float(robot.support.height(x, y)) == pytest.approx(arena.ground.height_at(x, y),
                                                              abs=0.02)


@pytest.mark.parametrize("filter_from", ["feet", "z=0"])
def test_rising_ground_is_no_obstacle(standing: tuple, filter_from: str) -> None:
    arena, robot, ep = standing
    lid, model, data = robot.lidar, robot.model, robot.data
    saved = lid.ground
    lid.ground = saved if filter_from == "feet" else None
    try:
        mujoco.mj_kinematics(model, data)
        scan = lid.scan(data)
    finally:
        lid.ground = saved
    floor = (lid.geomid >= 0) & (model.geom_group[np.maximum(lid.geomid, 0)] == FLOOR_GEOM_GROUP)
    assert floor.sum() > 50  # the uphill half of the scan meets the ground within 8 m
    kept = floor & scan.hits & scan.returned
    if filter_from == "feet":
        assert not kept.any()
        assert not (ep.map.occupied & ~arena.world.occupied).any()  # the first scan's map
    else:  # measured from z = 0, the rising ground would be taken for obstacles
        assert kept.sum() > 50
