"""The MuJoCo world of a run: the arena's MJCF with the robot in it (``build_world``) and the
geom lookups the run needs (``WorldInfo``)."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import mujoco
import numpy as np

from trailblaze.policy.mapping.worlds import (
    WorldError,
    check_start,
)
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.custom import RobotSource
from trailblaze.sim.go1.description import GO1, RobotDescription
from trailblaze.sim.go1.model import RobotMode, attach_robot, place_robot
from trailblaze.sim.go1.revision import ModelRevision
from trailblaze.sim.world.arena import Arena, ObstacleRef
from trailblaze.sim.world.lidar import add_rangefinder_ring, park_rangefinders, ring_sensor_ids


@dataclass(frozen=True)
class WorldInfo:
    """What ``build_world`` made: the arena, the robot start and the geom-id lookups."""

    arena: Arena
    mode: RobotMode
    start_xy: tuple[float, float]
    """Robot start, world metres."""
    start_yaw: float
    """Robot start heading, radians (0 = +x, counter-clockwise)."""
    start_cell: tuple[int, int]
    obstacles: dict[int, ObstacleRef]
    """Geom id -> obstacle or wall it belongs to."""
    floor_geom: int
    prefix: str = ""
    """Name prefix of the robot's elements."""
    lidar_site: str = C.LIDAR_SITE
    """Full name of the robot's LiDAR site."""
    robot: RobotDescription = GO1
    """The robot's figures (``sim.go1.description``): the Go1's, or a user model's."""

    @property
    def obstacle_geom_ids(self) -> np.ndarray:
        return np.fromiter(self.obstacles.keys(), dtype=np.int64, count=len(self.obstacles))


def build_world(
    arena: Arena,
    mode: RobotMode = "legged",
    start_xy: tuple[float, float] | np.ndarray | None = None,
    start_yaw: float = 0.0,
    *,
    rangefinder_beams: int = 0,
    lidar_range: float = 5.0,
    prefix: str = "",
    revision: ModelRevision = "menagerie_2024",
    source: RobotSource | None = None,
) -> tuple[mujoco.MjModel, mujoco.MjData, WorldInfo]:
    """Compile the arena with the robot at ``start_xy`` [world m] heading ``start_yaw`` [rad].

    ``start_xy`` defaults to ``arena.central_start()``. The start cell must pass
    ``policy.mapping.worlds.check_start`` (WorldError field 'start'). ``rangefinder_beams`` > 0 adds
    the (parked) rangefinder ring of ``trailblaze.sim.world.lidar.add_rangefinder_ring`` with cutoff
    ``lidar_range`` [m], needed by ``MujocoLidar(method="rangefinder")``. The robot is
    placed with ``place_robot``; ``revision``: the robot model's (``sim.go1.revision``);
    ``source``: a user's quadruped MJCF instead of the Go1 (``sim.go1.custom``; its errors are
    ``RobotFileError``s naming the ``robot.*`` field).
    """
    if start_xy is None:
        start_xy = arena.central_start()
    x, y = (float(v) for v in np.asarray(start_xy, dtype=float)[:2])
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(start_yaw)):
        raise WorldError("start", f"pose must be finite, got ({x}, {y}, {start_yaw})")
    cell = arena.world_to_cell((x, y))
    check_start(arena.world, cell)
    spec = arena.world_spec()
    robot = attach_robot(spec, mode, x, y, start_yaw, prefix, revision, source)
    if rangefinder_beams > 0:
        add_rangefinder_ring(spec, rangefinder_beams, lidar_range, prefix + C.LIDAR_SITE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MuJoCo warns about the empty attach prefix
        model = spec.compile()
    if rangefinder_beams > 0:  # parked until a scan asks for them (sim/world/lidar.py)
        park_rangefinders(model, ring_sensor_ids(model, prefix + C.LIDAR_SITE))
    data = mujoco.MjData(model)
    if arena.spec.terrain.bodies_touch_ground:  # knees, thighs, hips, trunk meet the ground
        body = (model.geom_group == C.ROBOT_GEOM_GROUP) & (model.geom_conaffinity == C.BIT_OBSTACLE)
        model.geom_conaffinity[body] |= C.BIT_FLOOR
    ground_z = 0.0 if arena.ground is None else arena.ground.max_under(x, y, (0.3, 0.2))
    place_robot(model, data, x, y, start_yaw, prefix, ground_z=ground_z, robot=robot)
    lookup = {}
    for ref in arena.obstacle_refs():
        lookup[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, ref.name)] = ref
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    info = WorldInfo(
        arena, mode, (x, y), float(start_yaw), cell, lookup, floor, prefix, prefix + C.LIDAR_SITE,
        robot,
    )
    return model, data, info
