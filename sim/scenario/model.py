"""The scenario file's model: one strictly validated YAML file describes one physics experiment.

Every field has a default except ``name``. The arena section is the arena's own description
(``trailblaze.sim.world.spec.ArenaSpec``); the explorer names come from the explorer registry
and the locomotion modes from the robot model, so each choice is defined once. Loading,
messages and overrides: ``trailblaze.sim.scenario.loading``.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, get_args

from pydantic import Field, field_validator, model_validator

from trailblaze.policy.explorers.plugin import FORMS, is_plugin_spec
from trailblaze.policy.explorers.registry import EXPLORER_NAMES, LEARNED
from trailblaze.sim.go1.model import RobotMode
from trailblaze.sim.go1.revision import ModelRevision
from trailblaze.sim.go1.stack import Controller
from trailblaze.sim.realism.actuation import Actuation
from trailblaze.sim.realism.randomize import Randomize
from trailblaze.sim.realism.sensor_noise import Control
from trailblaze.sim.realism.tracking import Tracking
from trailblaze.sim.world.spec import ArenaSpec, PosFloat, StrictModel

LOCOMOTION_MODES: tuple[str, ...] = get_args(RobotMode)
MAX_RANGE_CELLS = 200
"""Largest LiDAR range in cells; a scan touches (2 x range)^2 cells."""


class Lidar(StrictModel):
    """Planar 360-degree rangefinder LiDAR on the trunk."""

    beams: Annotated[int, Field(ge=4, le=4096)] = 360
    """Number of beams, evenly spaced over 360 degrees."""
    range_m: Annotated[float, Field(gt=0, le=100)] = 5.0
    """Maximum range l, metres (the paper: 5.0 in simulation, 2.12 in the lab)."""
    mount_height_m: Annotated[float, Field(ge=0, le=1)] = 0.1
    """Height of the scan plane above the trunk origin, metres (go1.xml's lidar site: 0.1)."""
    noise_std_m: Annotated[float, Field(ge=0, le=1)] = 0.0
    """Gaussian range noise on every return, standard deviation in metres (0: exact; 2-D
    LiDAR datasheets give about 0.01-0.03)."""
    dropout: Annotated[float, Field(ge=0, lt=1)] = 0.0
    """Probability that a beam gives no return; a dropped beam is unknown, never free."""
    quantization_m: Annotated[float, Field(ge=0, le=1)] = 0.0
    """Range resolution, metres: returns are rounded to multiples of it (0: none)."""
    tilt_with_body: bool = False
    """Beams follow the trunk's roll and pitch (false: levelled); returns whose hit point lies
    below ``floor_filter_m`` above the ground are dropped as floor hits."""
    floor_filter_m: Annotated[float, Field(ge=0, le=1)] = 0.05
    """With ``tilt_with_body``: returns ending lower than this above the ground are floor."""
    min_range_m: Annotated[float, Field(ge=0, le=10)] = 0.0
    """Blind zone, metres: returns nearer than this are missing (no return: unknown, never
    free), as below a real LiDAR's minimum range (RPLIDAR A-series: 0.15; 0: none)."""
    scan_period_s: Annotated[float, Field(ge=0, le=1)] = 0.0
    """Time one turn of the head takes, seconds (RPLIDAR A2 at 10 Hz: 0.1): each beam is cast
    at its own time over the turn while the robot moves, and the scan is read unskewed at
    the pose of its reading (sim/world/lidar_effects.py). 0: every beam at once."""
    dropout_run_beams: Annotated[float, Field(ge=0, le=1000)] = 0.0
    """Mean length of a run of neighbouring beams that drop out together, beams (>= 1; the
    dropped share stays ``dropout``); 0: each beam drops on its own."""

    @model_validator(mode="after")
    def _check(self) -> Lidar:
        if self.min_range_m >= self.range_m:
            raise ValueError(f"min_range_m: {self.min_range_m} m must be below range_m "
                             f"{self.range_m} m")
        run, d = self.dropout_run_beams, self.dropout
        if run and (run < 1 or run < d / (1 - d)):
            raise ValueError(f"dropout_run_beams: must be 0 or >= max(1, dropout / (1 - "
                             f"dropout)) = {max(1.0, d / (1 - d)):.3g}, got {run}")
        return self


class Localization(StrictModel):
    """Where the robot thinks it is: the pose the map and the walker use."""

    mode: Literal["ground_truth", "noisy", "odometry", "leg_odometry"] = "ground_truth"
    """ground_truth: the simulator's pose; noisy: it plus Gaussian noise and a drifting bias;
    odometry: dead reckoning from the IMU gyro (yaw) and the trunk velocimeter (xy), with
    sensor noise and bias, so it drifts; leg_odometry (legged): yaw from the gyro as odometry,
    xy from the stance feet's kinematics (noisy joint encoders, the IMU's attitude), so foot
    slip corrupts it as on the robot."""
    noise_std_m: Annotated[float, Field(ge=0, le=1)] = 0.02
    """noisy: Gaussian noise on x and y of every estimate, metres."""
    yaw_noise_std_rad: Annotated[float, Field(ge=0, le=1)] = 0.01
    """noisy: Gaussian noise on the yaw of every estimate, radians."""
    drift_m_per_m: Annotated[float, Field(ge=0, le=1)] = 0.02
    """noisy: the bias random-walks by this standard deviation per square-root metre walked
    (x and y: std 0.1 m after 1 m, 0.2 m after 4 m at 0.1), smoothly: a step per 0.25 m
    walked, linear in between."""
    gyro_noise_std_rad_s: Annotated[float, Field(ge=0, le=1)] = 0.005
    """odometry: white noise on the gyro's yaw rate, rad/s per control step."""
    gyro_bias_std_rad_s: Annotated[float, Field(ge=0, le=0.1)] = 0.002
    """odometry: the gyro's constant yaw-rate bias is drawn with this std, rad/s."""
    velocity_noise_std_mps: Annotated[float, Field(ge=0, le=1)] = 0.05
    """odometry: white noise on each body-frame velocity reading, m/s."""
    encoder_noise_std_rad: Annotated[float, Field(ge=0, le=0.1)] = 0.001
    """leg_odometry: white noise on every joint angle the estimator reads, rad."""
    velocity_scale_std: Annotated[float, Field(ge=0, le=0.5)] = 0.03
    """odometry: the velocity readings' scale error (foot slip, leg-length error) is drawn
    with this std, per axis."""
    scan_matching: bool = False
    """odometry / leg_odometry: align each mapped scan with the hits of the scans before it
    (point-to-line ICP, ``sim/realism/scan_match.py``) and correct the estimate by the offset,
    as a LiDAR SLAM front end does on the robot; a match with too few inliers or too large a
    correction is rejected and the odometry kept."""

    @model_validator(mode="after")
    def _check(self) -> Localization:
        if self.scan_matching and self.mode not in ("odometry", "leg_odometry"):
            raise ValueError(f"scan_matching: true needs mode odometry or leg_odometry, "
                             f"got mode {self.mode}")
        return self


_HalfExtent = Annotated[float, Field(ge=0, le=2)]


class LegNames(StrictModel):
    """One leg's names in a robot.model file."""

    joints: tuple[str, str, str]
    """Its abduction, hip and knee hinge joints, in that order."""
    foot: str | None = None
    """Its foot geom or site (default: the leg's name, e.g. FR, else FR_foot)."""


class LidarMount(StrictModel):
    """Where the LiDAR sits on a robot.model file's robot."""

    body: str
    """The body it is fixed to (the file's name)."""
    offset: tuple[float, float, float] = (0.0, 0.0, 0.1)
    """Its position in that body's frame, metres (replaces lidar.mount_height_m)."""


class Robot(StrictModel):
    """The robot and its sensor."""

    model: str = "go1"
    """go1 (the shipped robot) or the path of a 12-joint quadruped MJCF file, .xml (MuJoCo
    Menagerie's layout: floating base, legs of abduction / hip / knee, a foot per leg;
    relative: from the working directory, else from the scenario file's folder;
    docs/ROBOTS.md)."""
    lidar: Lidar = Lidar()
    """LiDAR."""
    footprint_m: tuple[_HalfExtent, _HalfExtent] = (0.45, 0.22)
    """Half extents [x, y] of the box the body needs clear, metres (the walker keeps the Go1
    facing +x): walking a cell move, the rear thighs reach 0.43 m behind the trunk (swing,
    the yaw kick at the trot's start, arrival tolerance; 0.40 let one touch a cylinder,
    docs/RESULTS.md), the body 0.19 m to a side, plus margin. A move is feasible only if
    this box swept along its path between cell centres holds no LiDAR hit. [0, 0] gives the
    paper's grid-only safety filter, under which the real body touches obstacles
    (docs/RESULTS.md)."""
    localization: Localization = Localization()
    """Pose estimate."""
    latency_s: Annotated[float, Field(ge=0, le=1)] = 0.0
    """Sensing delay, seconds: each decision maps the scan and pose estimate taken this long
    before it (0: the current ones)."""
    control: Control = Control()
    """What the legged controller reads (IMU, encoder noise) and its motor model (legged only;
    every field off by default)."""
    actuation: Actuation = Actuation()
    """Between the controller's joint targets and the motors: the delay (legged only; off by
    default; sim/realism/actuation.py)."""
    model_revision: ModelRevision = "menagerie_2024"
    """menagerie_2024 (the default: inertials, COMs, rotor inertia, joint damping and friction
    loss corrected to MuJoCo Menagerie's Go1: 12.74 kg; sim/go1/revision.py) or legacy
    (go1.xml as shipped: the results measured before the correction became the default)."""
    controller: Controller = "raibert"
    """The legged locomotion stack below the velocity-command interface (sim/go1/stack.py):
    raibert (the Raibert-style trot with IK and joint PD: every earlier result) or mpc (convex
    MPC: ground reaction forces from a QP over a single-rigid-body model; docs/LOCOMOTION.md).
    Planar runs have no legs and ignore it."""
    tracking: Tracking | None = None
    """Planar runs only: the robot's velocity tracking (per-axis gain, bias, noise, one
    first-order lag) between the follower's command and the servos, as ``trailblaze calibrate``
    fits it from a log of the real robot; null: ideal servos (every earlier result)."""
    legs: dict[Literal["FR", "FL", "RR", "RL"], LegNames] | None = None
    """With a model file: the joint and foot names of the legs whose names are not
    Menagerie's (FR_hip_joint, FR_thigh_joint, FR_calf_joint, foot FR)."""
    lidar_mount: LidarMount | None = None
    """With a model file: the LiDAR's body and offset (default: the base, 0.1 m above its
    origin, at lidar.mount_height_m)."""

    @field_validator("model")
    @classmethod
    def _model(cls, v: str) -> str:
        if v != "go1" and not v.lower().endswith(".xml"):
            raise ValueError(f"must be go1 or the path of a quadruped MJCF file (.xml), got {v!r}")
        return v

    @model_validator(mode="after")
    def _file_only(self) -> Robot:
        for name in ("legs", "lidar_mount"):
            if getattr(self, name) is not None and self.model == "go1":
                raise ValueError(f"{name}: only with a robot.model file, not go1")
        return self


class ExplorerSection(StrictModel):
    """Which explorer picks the waypoints (always behind the safety filter)."""

    name: str = "tour"
    """tour (the default: the best explorer of record, docs/EXPLORATION.md: a TSP tour over
    frontier viewpoints), utility (the default before it), sga (the shipped learned policy),
    sga-paper (the paper's networks), gnn-tour, frontier, mmpf, random, or a plugin explorer
    package.module:attr / path/to/file.py:attr (a relative path: from the scenario file's
    folder, else the working directory; docs/PLUGINS.md)."""
    checkpoint: str | None = None
    """GNN checkpoint path (sga / sga-paper only): absolute, or relative to the working
    directory, else to the scenario file's folder; default: the shipped checkpoint."""
    greedy: bool = False
    """Learned policies take their most likely action instead of sampling."""

    @field_validator("name")
    @classmethod
    def _known(cls, v: str) -> str:
        if v not in EXPLORER_NAMES and not is_plugin_spec(v):
            raise ValueError(f"must be one of {', '.join(EXPLORER_NAMES)}, or a plugin {FORMS}"
                             f", got {v!r}")
        return v

    @model_validator(mode="after")
    def _check(self) -> ExplorerSection:
        if self.checkpoint is not None and self.name not in LEARNED:
            raise ValueError(f"checkpoint: only for sga / sga-paper, not {self.name!r}")
        return self


class Limits(StrictModel):
    """When a run ends (whichever comes first)."""

    target_coverage: Annotated[float, Field(gt=0, le=1)] = 0.98
    """Coverage rho* at which the run ends with status target_reached."""
    max_decisions: Annotated[int, Field(ge=1, le=1_000_000)] = 2500
    """Decision budget n_s*; status budget_spent when used up."""
    max_sim_time_s: PosFloat = 3600.0
    """Simulated-time budget, seconds; status budget_spent when used up."""
    move_timeout_s: PosFloat = 20.0
    """Sim time allowed for one waypoint move before the walker gives up, seconds."""
    stuck_decisions: Annotated[int, Field(ge=0, le=1_000_000)] = 100
    """Decisions in a row in which no move changed the map or the robot's cell, with
    frontiers left, after which the run ends with status stuck (0: never)."""
    stuck_map_decisions: Annotated[int, Field(ge=0, le=1_000_000)] = 300
    """Decisions in a row in which the map did not change wherever the robot walked (pacing
    among known cells), with frontiers left, after which the run ends with status stuck
    (0: never). Longer than any trip through known cells to a reachable frontier: a 50 x 50
    map is crossed in under 100 moves."""
    pacing_decisions: Annotated[int, Field(ge=0, le=1_000_000)] | None = None
    """Decisions in a row whose scans found nothing new while the robot kept to a few cells
    (at most a third as many distinct cells as decisions: standing still, pacing between two
    cells, circling a short loop), with a reachable frontier left, after which the run ends
    with status stuck (0: never). None (default): scaled to the arena, half its cell count
    between 10 and 100 (``pacing_window``): a shortest trip through known cells visits each
    cell once, so it never revisits a few cells like this."""


class RecordingSection(StrictModel):
    """The Rerun recording."""

    path: str | None = None
    """.rrd path (relative to the working directory); default runs/<name>/run.rrd."""
    body_pose_rate_hz: Annotated[float, Field(gt=0, le=500)] = 25.0
    """Rate at which the robot's body poses are logged, Hz of sim time."""


class Mapping(StrictModel):
    """The robot's occupancy map (``trailblaze.policy.mapping.dynamic``)."""

    clear_dynamic: bool = False
    """Forget hits where later beams pass (a hit / miss log-odds per cell), so that a walking
    person's trail of hits fades; off: every hit stays (the forest and lab runs)."""


class Scenario(StrictModel):
    """One physics experiment."""

    name: Annotated[str, Field(min_length=1, max_length=100, pattern=r"^[A-Za-z0-9_.-]+$")]
    """Scenario name (letters, digits, _ . -); default output folder runs/<name>/."""
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0
    """Seed of every random draw (arena, start, policy sampling, sensor noise)."""
    arena: ArenaSpec = ArenaSpec()
    """Arena."""
    robot: Robot = Robot()
    """Robot."""
    start: Literal["random"] | tuple[Annotated[int, Field(ge=0)], Annotated[int, Field(ge=0)]] = (
        "random"
    )
    """Start cell [i (row, along y), j (column, along x)] or "random" (a free cell of the
    largest connected free region)."""
    explorer: ExplorerSection = ExplorerSection()
    """Explorer."""
    locomotion: RobotMode = "legged"
    """legged: trot controller on the legged robot; planar: velocity-servoed trunk (NOT legged
    physics; fast)."""
    limits: Limits = Limits()
    """Stop conditions."""
    randomize: Randomize = Randomize()
    """Domain randomization per seed (every field off unless set)."""
    recording: RecordingSection = RecordingSection()
    """Recording."""
    mapping: Mapping = Mapping()
    """The robot's map."""

    @model_validator(mode="after")
    def _check(self) -> Scenario:
        reach = self.robot.lidar.range_m / self.arena.cell_size_m
        if reach > MAX_RANGE_CELLS:
            raise ValueError(
                f"robot.lidar.range_m: {self.robot.lidar.range_m} m is {reach:.0f} cells of "
                f"{self.arena.cell_size_m} m; at most {MAX_RANGE_CELLS} cells (memory per scan)"
            )
        kind = self.arena.terrain.kind
        if self.locomotion == "planar" and kind != "flat":
            raise ValueError(
                f"arena.terrain.kind: {kind!r} needs locomotion legged (the planar body keeps "
                "its height over z = 0 and would pass through the ground); planar allows flat"
            )
        if self.robot.localization.mode == "leg_odometry" and self.locomotion != "legged":
            raise ValueError("robot.localization.mode: leg_odometry needs locomotion legged "
                             "(the feet's kinematics); planar allows ground_truth, noisy, "
                             "odometry")
        if self.start != "random" and self.arena.kind == "forest":  # a map's size: its file
            rows, cols = self.arena.shape
            i, j = self.start
            if i >= rows or j >= cols:
                raise ValueError(
                    f"start: cell [{i}, {j}] is outside the {rows} x {cols} grid "
                    f"(i < {rows}, j < {cols})"
                )
        return self


def schema() -> dict[str, Any]:
    """JSON schema of a scenario file."""
    return Scenario.model_json_schema()
