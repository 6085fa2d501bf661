"""Settings and results of the walker: gains, speed limits, fall limits, a move's outcome, and
the hooks it calls (physics observers, the actuation between its targets and the motors)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal, Protocol

import mujoco
import numpy as np

from trailblaze.sim.go1.description import RobotDescription
from trailblaze.sim.go1.gait import GaitParams

# Fall detection limits (checked every control step).
FALL_MIN_TRUNK_HEIGHT_M: float = 0.14  # trunk origin below this height above the ground -> fell
# (the ground under the trunk: z = 0 on flat ground, Walker.ground_height's ray cast elsewhere)
FALL_MAX_TILT_RAD: float = 0.8  # angle between trunk z axis and world z above this -> fell
GRAVITY: float = 9.81  # m/s^2

_DIVERGENCE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)

MoveStatus = Literal["arrived", "timeout", "fell"]


@dataclass(frozen=True)
class WalkerConfig:
    """Walker settings (units in names; frames: commands in the trunk frame, targets in world).

    control_dt_s: legged controller period (physics substeps = control_dt_s / model timestep);
    planar_control_dt_s: the same in planar mode.
    kp / kd: joint PD gains [N m/rad, N m s/rad] written into the actuators.
    max_speed_mps: cap on the commanded planar speed; pos_gain: P gain [1/s] from position
    error to velocity; max_accel_mps2: command slew limit; yaw_gain / max_yaw_rate: heading hold
    (the heading at the start of a move is held; moves are walked sideways / diagonally).
    arrive_tol_m: final-target tolerance; settle_speed_mps: trunk speed below which the robot
    counts as settled; pass_tol_m: distance at which an intermediate target counts as passed;
    stop_radius_m: distance to the final target at which the trot stops (feet down).
    attitude_gain: extra stance-height correction per rad of roll/pitch error [m/(m rad)].
    lag_attitude_gain: the same when the robot has an actuation delay (``Walker.lag_s`` > 0).
    The attitude loop acts through joint targets; with targets reaching the motors 60 ms late
    the full gain of 1.0 over-corrects each roll/pitch error a control period after it is
    gone and the trunk rocks itself over. Measured on hardware_like's realism without boxes
    (a 1 m x 0.6 m loop of six moves, seeds 0-2): 1.0 fell 3 of 3 at 60 ms of lag, 0.5 walked
    3 of 3 at 60 and 90 ms (0.3: 2 of 3 at 120 ms). Without lag the full gain stays.
    velocity_ki [1/s], velocity_int_limit [m/s; x2.5 in rad/s for yaw]: integral correction of
    the stance sweep so the measured body twist (velocimeter, gyro) matches the command.
    velocity_ref_tau_s: time constant [s] of the first-order reference model the integral
    compares the measured twist with (the command lagged like the body follows it). Without it
    the integral wound up during every slew-limited command ramp (the trunk lags the sweep by
    ~0.15 s), saturated, and overdrove the next stretch (0.7 m/s sideways for a 0.5 m/s
    command); at a diagonal route's corner that overspeed turned into a growing roll/yaw
    oscillation and falls with no collision.
    """

    control_dt_s: float = 0.02
    planar_control_dt_s: float = 0.04
    kp: float = 60.0
    kd: float = 2.0
    gait: GaitParams = field(default_factory=GaitParams)
    max_speed_mps: float = 0.5
    pos_gain: float = 2.0
    max_accel_mps2: float = 2.0
    yaw_gain: float = 2.0
    max_yaw_rate: float = 1.0
    arrive_tol_m: float = 0.08
    settle_speed_mps: float = 0.1
    pass_tol_m: float = 0.2
    stop_radius_m: float = 0.04
    attitude_gain: float = 1.0
    lag_attitude_gain: float = 0.5
    velocity_ki: float = 3.0
    velocity_int_limit: float = 0.2
    velocity_ref_tau_s: float = 0.16
    planar_speed_scale: float = 1.0


def config_for(robot: RobotDescription) -> WalkerConfig:
    """The walker's default settings for ``robot``: the Go1's ``WalkerConfig()``; another
    model walks at its own stance height with the swing height scaled by its leg length."""
    cfg = WalkerConfig()
    if robot.is_go1:
        return cfg
    gait = replace(cfg.gait, leg_height_m=robot.stance_height,
                   swing_height_m=round(cfg.gait.swing_height_m * robot.gait_scale(), 4))
    return replace(cfg, gait=gait)


@dataclass(frozen=True)
class MoveResult:
    """Outcome of Walker.walk_to.

    status: "arrived" | "timeout" | "fell" (physics divergence is "fell" with reason
    "physics diverged"); xy [m] and yaw [rad] final world pose; elapsed_s sim time;
    distance_m planar path length walked.
    """

    status: MoveStatus
    reason: str
    xy: tuple[float, float]
    yaw: float
    elapsed_s: float
    distance_m: float


def _quat_to_mat(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (world from trunk) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )



class PhysicsHook(Protocol):
    """Something that looks at the physics after individual steps (not only per control step)."""

    @property
    def wants_every_step(self) -> bool: ...

    def after_physics_step(self, data: mujoco.MjData) -> None: ...


class ActuationHook(Protocol):
    """Carries the joint targets the controller wrote into ``ctrl`` to the motors."""

    def reset(self, data: mujoco.MjData) -> None: ...

    def command(self, data: mujoco.MjData) -> None: ...
