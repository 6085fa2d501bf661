"""The physics world's 2D LiDAR: MuJoCo ray casts from the robot's LiDAR site into a ``Scan``.

Two methods, both returning ``occupancy.Scan`` so ``OccupancyMap.integrate`` is the same
call as in the grid world:

* ``"multiray"`` (default): one ``mujoco.mj_multiRay`` call. Rays are **levelled**: they
  start at the site's world position, lie in the horizontal plane and are spread over 360
  degrees from the site's yaw (the heading of its x axis). Ranges are therefore horizontal
  distances, trunk pitch/roll never points a beam at the floor, and rays test only geom
  group ``WORLD_GEOM_GROUP`` (0: obstacles and walls), so they can never hit the robot
  (group 3) or the floor (group 1, ``trailblaze.sim.world.arena.FLOOR_GEOM_GROUP``).
* ``"rangefinder"``: a ring of ``rangefinder`` sensors on sites attached to the LiDAR site's
  body (what MJCF ``<replicate count="N" euler="0 0 1">`` of a site + rangefinder gives;
  MjSpec has no replicate element, so ``add_rangefinder_ring`` adds the N copies). These
  beams are **body-fixed**: they tilt with the trunk. Each range is projected onto the
  horizontal plane and the beam angle is its world heading; a beam ending below
  ``floor_clearance`` is taken as a floor hit and reported as a miss. MuJoCo's rangefinder
  ignores geom groups and excludes only the site's own body, so it relies on the robot's
  other geoms lying below the LiDAR plane (true for the Go1 in any walking pose).

Cost: 360 rangefinders evaluated on every ``mj_step`` dominate the step (~300 us per step on
the 2-core dev machine vs ~45 us without them). The ring is therefore *parked*: its sensors'
``model.sensor_needstage`` is set to ``mjSTAGE_NONE`` so ``mj_sensorPos`` skips them, and
``scan`` un-parks them for one ``mj_sensorPos`` call. The IMU sensors keep working. This edits
the shared ``MjModel`` in place (ids looked up by name); it is not thread-safe.

Sensor realism (multiray only, all off by default; ``robot.lidar`` in docs/SCENARIOS.md):
Gaussian range noise and quantization on every return, beam dropout (range NaN: no return,
read as unknown by ``OccupancyMap.integrate``), and ``tilt_with_body``: the beams keep the
site's roll and pitch and also test the floor's group, like a real trunk-mounted LiDAR. The
robot-side floor filter then drops every return whose hit point lies below ``floor_filter_m``
above the ground the robot believes in: ``ground`` (``terrain.SupportPlane``: the plane
through the feet, from leg kinematics and the IMU attitude, both known on board; the hit geom
is not), or the plane z = 0 on flat ground. A dropped floor return keeps its range as free
space but is no hit (``Scan.returned``). Noise comes from the ``rng`` passed in.

Both methods use the kinematics currently in ``data`` (``site_xpos``/``geom_xpos``): after
``mj_step`` these are from the start of the step (one timestep behind ``qpos``); call
``mujoco.mj_kinematics`` first if that matters.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import mujoco
import numpy as np

from trailblaze.policy.mapping.occupancy import Scan, uniform_angles
from trailblaze.sim.geometry import quat_mul
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.world.lidar_effects import RollingScan, clustered_dropout

LidarMethod = Literal["multiray", "rangefinder"]
_RAY_DATA_DIST = 1 << int(mujoco.mjtRayDataField.mjRAYDATA_DIST)


def ring_site_name(site: str, k: int) -> str:
    """Name of the k-th rangefinder site of the ring on LiDAR site ``site``."""
    return f"{site}_ray{k:03d}"


def ring_sensor_name(site: str, k: int) -> str:
    """Name of the k-th rangefinder sensor of the ring on LiDAR site ``site``."""
    return f"{site}_range{k:03d}"


def add_rangefinder_ring(
    spec: mujoco.MjSpec, beams: int = 360, max_range: float = 5.0, site: str = C.LIDAR_SITE
) -> None:
    """Add ``beams`` rangefinders around the z axis of LiDAR site ``site`` (in place).

    Ring site k sits at the LiDAR site and its z axis (the rangefinder's beam) points along
    the site's x axis rotated by k * 360/beams degrees about the site's z axis. Sensor
    cutoff = ``max_range`` [m]: farther geoms are ignored and read as max_range.
    """
    if beams < 1:
        raise ValueError(f"rangefinder beams must be >= 1, got {beams}")
    if not max_range > 0:
        raise ValueError(f"lidar range must be > 0 m, got {max_range}")
    lidar = spec.site(site)
    if lidar is None:
        raise ValueError(f"no site named {site!r} in the spec")
    body = lidar.parent
    base = np.asarray(lidar.quat, dtype=float)
    z_to_x = np.array([math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0])
    for k, a in enumerate(uniform_angles(beams)):
        yaw = np.array([math.cos(a / 2), 0.0, 0.0, math.sin(a / 2)])
        name = ring_site_name(site, k)
        body.add_site(
            name=name,
            pos=list(lidar.pos),
            quat=list(quat_mul(quat_mul(base, yaw), z_to_x)),
            group=C.ROBOT_GEOM_GROUP,
            size=[0.005, 0.005, 0.005],
        )
        spec.add_sensor(
            name=ring_sensor_name(site, k),
            type=mujoco.mjtSensor.mjSENS_RANGEFINDER,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=name,
            cutoff=float(max_range),
            intprm=[_RAY_DATA_DIST, 0, 0],
        )


def ring_sensor_ids(model: mujoco.MjModel, site: str = C.LIDAR_SITE) -> np.ndarray:
    """Sensor ids of the rangefinder ring on ``site``, in beam order (empty if none)."""
    ids = []
    while True:
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, ring_sensor_name(site, len(ids)))
        if sid < 0:
            return np.asarray(ids, dtype=np.int64)
        ids.append(sid)


def park_rangefinders(model: mujoco.MjModel, sensor_ids: np.ndarray) -> None:
    """Stop ``mj_step`` from evaluating these sensors (see module docstring)."""
    model.sensor_needstage[np.asarray(sensor_ids, dtype=np.int64)] = int(
        mujoco.mjtStage.mjSTAGE_NONE
    )


class MujocoLidar:
    """360-degree planar LiDAR on the robot's LiDAR site; ``scan(data)`` returns a ``Scan``.

    beams: number of beams; max_range: range l [m], misses and anything farther read as
    max_range; site: full name of the LiDAR site; method: "multiray" or "rangefinder" (the
    model must have been built with a ring of exactly ``beams`` rangefinders, e.g.
    ``build_world(..., rangefinder_beams=beams)``); geomgroups: geom groups the multiray
    beams test; floor_clearance: rangefinder beams ending below this height [m] are misses;
    ground: the robot's ground height at world (x, y) arrays that floor_clearance is measured
    from (None: z = 0).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        beams: int = 360,
        max_range: float = 5.0,
        site: str = C.LIDAR_SITE,
        method: LidarMethod = "multiray",
        geomgroups: tuple[int, ...] = (C.WORLD_GEOM_GROUP,),
        floor_clearance: float = 0.05,
        *,
        noise_std_m: float = 0.0,
        dropout: float = 0.0,
        quantization_m: float = 0.0,
        tilt_with_body: bool = False,
        rng: np.random.Generator | None = None,
        ground: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
        min_range_m: float = 0.0,
        scan_period_s: float = 0.0,
        dropout_run_beams: float = 0.0,
        dropout_rng: np.random.Generator | None = None,
    ) -> None:
        if beams < 1:
            raise ValueError(f"lidar beams must be >= 1, got {beams}")
        if not max_range > 0:
            raise ValueError(f"lidar range must be > 0 m, got {max_range}")
        if method not in ("multiray", "rangefinder"):
            raise ValueError(f"lidar method must be 'multiray' or 'rangefinder', got {method!r}")
        if not 0 <= min_range_m < max_range:
            raise ValueError(f"lidar min_range_m must be in [0, {max_range}), got {min_range_m}")
        if scan_period_s < 0 or (scan_period_s > 0 and method != "multiray"):
            raise ValueError(f"lidar scan_period_s must be >= 0 (> 0: method multiray only), "
                             f"got {scan_period_s} with {method!r}")
        self.model = model
        self.beams = int(beams)
        self.max_range = float(max_range)
        self.method: LidarMethod = method
        self.floor_clearance = float(floor_clearance)
        self.site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
        if self.site_id < 0:
            raise ValueError(f"no site named {site!r} in the model")
        self.body_id = int(model.site_bodyid[self.site_id])
        self.offsets = uniform_angles(self.beams)
        """Beam angles relative to the site's heading, radians."""
        self._vec = np.zeros((self.beams, 3))
        self._dist = np.zeros(self.beams)
        self.geomid = np.full(self.beams, -1, dtype=np.int32)
        """Geom hit by each multiray beam in the last scan (-1: none)."""
        self.noise_std_m, self.dropout = float(noise_std_m), float(dropout)
        self.quantization_m, self.tilt_with_body = float(quantization_m), bool(tilt_with_body)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.ground = ground
        self.min_range_m = float(min_range_m)
        """Returns nearer than this are missing (NaN), as below a real LiDAR's blind zone."""
        self.dropout_run_beams = float(dropout_run_beams)
        """Mean length of a run of dropped neighbouring beams (0: each beam on its own)."""
        self.dropout_rng = dropout_rng if dropout_rng is not None else self.rng
        self.beam_times = np.zeros(self.beams)
        """Sim time each beam of the last scan was cast, seconds."""
        self.rolling = RollingScan(self, scan_period_s) if scan_period_s > 0 else None
        """With ``scan_period_s`` > 0: the beams cast one by one over the scan while the
        physics runs (``lidar_effects.RollingScan``, a ``Walker.physics_hooks`` entry)."""
        self.surfaces = None
        """Per-surface effects (``trailblaze.sim.world.surfaces.SurfaceModel``: dark
        surfaces), applied to multiray scans; None: every surface matte."""
        self._groups = np.zeros(6, dtype=np.uint8)
        self._groups[list(geomgroups)] = 1
        if method == "rangefinder":
            ids = ring_sensor_ids(model, site)
            if len(ids) != self.beams:
                raise ValueError(
                    f"method 'rangefinder' needs a ring of {self.beams} rangefinders on {site!r}, "
                    f"the model has {len(ids)}; build it with rangefinder_beams={self.beams}"
                )
            self._sensors = ids
            self._adr = model.sensor_adr[ids].astype(np.int64)
            self._ring_sites = model.sensor_objid[ids].astype(np.int64)
            park_rangefinders(model, ids)

    def heading(self, data: mujoco.MjData) -> float:
        """World yaw of the site's x axis, radians."""
        m = data.site_xmat[self.site_id]
        return math.atan2(m[3], m[0])

    def scan(self, data: mujoco.MjData) -> Scan:
        """One 360-degree scan from the site's current pose (world frame, metres)."""
        if self.method == "rangefinder":
            return self._scan_rangefinder(data)
        origin = np.array(data.site_xpos[self.site_id], dtype=float)
        angles = self.heading(data) + self.offsets
        self._vec[:] = self.directions(data, self.offsets)
        if self.rolling is None:
            self.cast(data, origin, self._vec, self.geomid, self._dist)
            self.beam_times[:] = float(data.time)
        else:  # each beam as cast at its own time; the scan is stamped with the pose now
            self.rolling.collect(data)
        ranges = self._dist.copy()
        ranges[(ranges < 0) | (ranges >= self.max_range)] = self.max_range
        if self.surfaces is not None:
            ranges = self.surfaces.apply(self.geomid, ranges, self.max_range, self.rng)
        if not (self.noise_std_m or self.dropout or self.quantization_m or self.tilt_with_body
                or self.min_range_m):
            return Scan(origin[:2], angles, ranges, self.max_range)
        return self._realistic(origin, ranges, float(angles[0]))

    def directions(self, data: mujoco.MjData, offsets: np.ndarray) -> np.ndarray:
        """(k, 3) world directions of the beams at ``offsets`` from the site's heading: in the
        site's own xy plane with ``tilt_with_body``, else levelled."""
        if self.tilt_with_body:  # beams in the site's own xy plane
            m = np.asarray(data.site_xmat[self.site_id]).reshape(3, 3)
            return (m[:, :2] @ np.stack([np.cos(offsets), np.sin(offsets)])).T
        a = self.heading(data) + offsets
        return np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)

    def cast(self, data: mujoco.MjData, origin: np.ndarray, vec: np.ndarray,
             geomid: np.ndarray, dist: np.ndarray) -> None:
        """MuJoCo rays from ``origin`` along the rows of ``vec``, into ``geomid`` and ``dist``."""
        mujoco.mj_multiRay(self.model, data, origin, np.ascontiguousarray(vec).ravel(),
                           self._groups, 1, self.body_id, geomid, dist, None, len(vec),
                           self.max_range)

    def _realistic(self, origin: np.ndarray, ranges: np.ndarray, heading: float) -> Scan:
        """Noise, quantization, dropout and (tilted) projection + floor filter of one scan."""
        hit = ranges < self.max_range
        if self.noise_std_m:
            ranges = ranges + np.where(hit, self.rng.normal(0.0, self.noise_std_m, self.beams), 0)
        if self.quantization_m:
            ranges = np.where(hit, np.round(ranges / self.quantization_m) * self.quantization_m,
                              ranges)
        ranges = np.clip(ranges, 0.0, None)
        ranges[ranges >= self.max_range] = self.max_range
        if self.min_range_m:  # inside the blind zone (along the beam): no return, never free
            ranges[ranges < self.min_range_m] = np.nan
        hit = ranges < self.max_range
        vec = self._vec
        horiz = np.hypot(vec[:, 0], vec[:, 1])
        angles = np.unwrap(np.arctan2(vec[:, 1], vec[:, 0]))
        angles += 2 * np.pi * np.round((heading - angles[0]) / (2 * np.pi))
        returned = np.ones(self.beams, dtype=bool)
        if self.tilt_with_body:
            reach = np.where(hit, ranges, 0.0)
            above = origin[2] + reach * vec[:, 2] - self._ground(origin, reach, vec)
            returned = ~(hit & (above < self.floor_clearance))
            ranges = np.where(hit, ranges * horiz, ranges)
        if self.dropout and self.dropout_run_beams:
            ranges[clustered_dropout(self.beams, self.dropout, self.dropout_run_beams,
                                     self.dropout_rng)] = np.nan
        elif self.dropout:
            ranges[self.rng.random(self.beams) < self.dropout] = np.nan
        return Scan(origin[:2], angles, ranges, self.max_range, returned)

    def _scan_rangefinder(self, data: mujoco.MjData) -> Scan:
        m = self.model
        m.sensor_needstage[self._sensors] = int(mujoco.mjtStage.mjSTAGE_POS)
        try:
            mujoco.mj_sensorPos(m, data)
        finally:
            park_rangefinders(m, self._sensors)
        dist = np.array(data.sensordata[self._adr], dtype=float)
        zaxis = data.site_xmat[self._ring_sites].reshape(-1, 3, 3)[:, :, 2]
        origin = np.array(data.site_xpos[self.site_id], dtype=float)
        hit = (dist >= 0) & (dist < self.max_range)
        horiz = np.hypot(zaxis[:, 0], zaxis[:, 1])
        ranges = np.where(hit, dist * horiz, self.max_range)
        reach = np.where(hit, dist, 0.0)
        above = origin[2] + reach * zaxis[:, 2] - self._ground(origin, reach, zaxis)
        ranges[hit & (above < self.floor_clearance)] = self.max_range
        ranges[ranges >= self.max_range] = self.max_range
        # Unwrapped, starting at the site heading, so a level ring is exactly uniform.
        angles = np.unwrap(np.arctan2(zaxis[:, 1], zaxis[:, 0]))
        angles += 2 * np.pi * np.round((self.heading(data) - angles[0]) / (2 * np.pi))
        return Scan(origin[:2], angles, ranges, self.max_range)

    def _ground(self, origin: np.ndarray, reach: np.ndarray, vec: np.ndarray) -> np.ndarray | float:
        """The robot's ground height under each beam's end point (0: the plane z = 0)."""
        if self.ground is None:
            return 0.0
        return self.ground(origin[0] + reach * vec[:, 0], origin[1] + reach * vec[:, 1])
