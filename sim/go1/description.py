"""One description of the quadruped the harness drives: the figures the walker, the leg IK,
the MPC, planar mode, the fall watch and the motion figures read, instead of the Go1's
constants.

``GO1`` is the shipped robot's (``sim/go1/constants.py``, so every Go1 run is unchanged);
``sim/go1/custom.py`` derives one from a user's MJCF file (``robot.model: path.xml``): link
lengths and offsets from the joint anchors at the zero pose, torque limits from its actuators,
mass from its bodies, the home pose as the standing pose at ``HOME_HEIGHT_FRACTION`` of the
leg's length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trailblaze.sim.go1 import constants as C

HOME_HEIGHT_FRACTION: float = 0.62
"""A derived model's home pose: hip-to-foot-centre height as a fraction of thigh + calf
length, foot straight below the hip (the Go1's home pose, thigh 0.9 rad / knee -1.8 rad, is
0.622 of its 0.426 m)."""
STANCE_HEIGHT_FRACTION: float = 0.61
"""A derived model's walking stance height, the same fraction (the Go1's gait: 0.26 m)."""
FALL_HEIGHT_FRACTION: float = 0.49
"""A derived model counts as fallen with its trunk below this fraction of its home height
(the Go1: 0.14 m of 0.285 m)."""


@dataclass(frozen=True)
class RobotDescription:
    """The figures of one 12-joint quadruped (legs FR, FL, RR, RL; joints abduction, hip,
    knee; trunk frame x forward, y left, z up; metres, radians, newton metres, kilograms)."""

    name: str
    hip_pos: tuple[tuple[float, float, float], ...]
    """Abduction-joint position of each leg in the trunk frame."""
    l1: tuple[float, float, float, float]
    """Signed lateral abduction-to-hip offset of each leg (+ left, - right)."""
    thigh_length: float
    """Hip joint to knee joint."""
    calf_length: float
    """Knee joint to foot-sphere centre."""
    foot_radius: float
    torque_limits: tuple[float, ...]
    """12 joint torque limits, leg-major (FR abduction, hip, knee, FL ...)."""
    joint_speed_limits: tuple[float, ...]
    """12 no-load joint speeds, rad/s (the motor model of ``robot.control``)."""
    home_joint_angles: tuple[float, float, float]
    """Abduction, hip, knee angle of every leg in the home pose."""
    home_trunk_height: float
    """Trunk origin above flat ground in the home pose."""
    stance_height: float
    """Hip-to-foot-centre height the gaits walk at."""
    fall_min_trunk_height: float
    """Trunk origin below this above the ground: fallen."""
    mass: float
    """Whole robot."""
    source: str = ""
    """The MJCF file it was derived from ('' for the shipped Go1)."""

    @property
    def hip_array(self) -> np.ndarray:
        return np.array(self.hip_pos, dtype=float)

    @property
    def l1_array(self) -> np.ndarray:
        return np.array(self.l1, dtype=float)

    @property
    def leg_length(self) -> float:
        return self.thigh_length + self.calf_length

    @property
    def is_go1(self) -> bool:
        return self.name == "go1"

    def gait_scale(self) -> float:
        """Leg length over the Go1's (swing heights and similar lengths scale with it)."""
        return self.leg_length / (C.THIGH_LENGTH + C.CALF_LENGTH)


GO1 = RobotDescription(
    name="go1",
    hip_pos=tuple((*C.HIP_OFFSETS_XY[leg], 0.0) for leg in C.LEG_NAMES),
    l1=(-C.THIGH_OFFSET_Y, C.THIGH_OFFSET_Y, -C.THIGH_OFFSET_Y, C.THIGH_OFFSET_Y),
    thigh_length=C.THIGH_LENGTH,
    calf_length=C.CALF_LENGTH,
    foot_radius=C.FOOT_RADIUS,
    torque_limits=tuple(C.TORQUE_LIMITS[C.JOINT_KINDS[k % 3]] for k in range(12)),
    joint_speed_limits=tuple(C.JOINT_SPEED_LIMITS[C.JOINT_KINDS[k % 3]] for k in range(12)),
    home_joint_angles=C.HOME_JOINT_ANGLES,
    home_trunk_height=C.HOME_TRUNK_HEIGHT,
    stance_height=0.26,
    fall_min_trunk_height=0.14,
    mass=12.74,
)
"""The shipped Go1 (``menagerie_2024`` mass; the legacy revision's is 12.03 kg: the walker and
MPC read the mass from the compiled model, not from here)."""


def standing_angles(thigh_length: float, calf_length: float, height: float
                    ) -> tuple[float, float, float]:
    """(abduction, hip, knee) [rad] with the foot centre ``height`` [m] straight below the hip
    joint, knee backward (negative knee angle), as ``ik.inverse`` would give."""
    lt, lc = thigh_length, calf_length
    cos3 = (height * height - lt * lt - lc * lc) / (2.0 * lt * lc)
    q3 = -math.acos(max(-1.0, min(1.0, cos3)))
    q2 = -math.atan2(lc * math.sin(q3), lt + lc * math.cos(q3))
    return 0.0, q2, q3


def derived(name: str, hip_pos: np.ndarray, l1: np.ndarray, thigh_length: float,
            calf_length: float, foot_radius: float, torque_limits: np.ndarray, mass: float,
            source: str) -> RobotDescription:
    """A description from a model's geometry: the home pose, stance and fall heights by the
    fractions above, joint speeds the Go1's (an MJCF file does not state them)."""
    legs = thigh_length + calf_length
    h_home = HOME_HEIGHT_FRACTION * legs
    hip_z = float(np.mean(hip_pos[:, 2]))
    home_height = h_home + foot_radius - hip_z
    return RobotDescription(
        name=name, hip_pos=tuple(tuple(float(v) for v in h) for h in hip_pos),
        l1=tuple(float(v) for v in l1),  # type: ignore[arg-type]
        thigh_length=float(thigh_length), calf_length=float(calf_length),
        foot_radius=float(foot_radius), torque_limits=tuple(float(v) for v in torque_limits),
        joint_speed_limits=GO1.joint_speed_limits,
        home_joint_angles=standing_angles(thigh_length, calf_length, h_home),
        home_trunk_height=round(home_height, 4),
        stance_height=round(STANCE_HEIGHT_FRACTION * legs, 4),
        fall_min_trunk_height=round(FALL_HEIGHT_FRACTION * home_height, 3),
        mass=float(mass), source=source)


__all__ = ["FALL_HEIGHT_FRACTION", "GO1", "HOME_HEIGHT_FRACTION", "STANCE_HEIGHT_FRACTION",
           "RobotDescription", "derived", "standing_angles"]
