"""Element names, paths and the collision-bit / geom-group scheme of the Go1-like robot."""

from __future__ import annotations

from pathlib import Path
from typing import Final

from trailblaze import resources

ASSETS_DIR: Final[Path] = resources.ASSETS_DIR
GO1_XML: Final[Path] = ASSETS_DIR / "go1" / "go1.xml"
SCENE_FLAT_XML: Final[Path] = ASSETS_DIR / "go1" / "scene_flat.xml"

# --- bodies, sites, joints, actuators (names as in go1.xml, before any attach prefix) ---
TRUNK_BODY: Final[str] = "trunk"
ROOT_JOINT: Final[str] = "root"  # freejoint of the trunk (legged mode)
LIDAR_SITE: Final[str] = "lidar"  # 0.1 m above the trunk centre
IMU_SITE: Final[str] = "imu"  # at the trunk origin, axes aligned with the trunk
LEG_NAMES: Final[tuple[str, ...]] = ("FR", "FL", "RR", "RL")
FEET_SITES: Final[tuple[str, ...]] = tuple(f"{leg}_foot" for leg in LEG_NAMES)
FOOT_GEOMS: Final[tuple[str, ...]] = tuple(f"{leg}_foot" for leg in LEG_NAMES)
JOINT_KINDS: Final[tuple[str, ...]] = ("hip", "thigh", "calf")
# 12 leg joints, in actuator order (leg-major: FR hip/thigh/calf, FL ..., RR ..., RL ...).
JOINT_NAMES: Final[tuple[str, ...]] = tuple(
    f"{leg}_{kind}_joint" for leg in LEG_NAMES for kind in JOINT_KINDS
)
ACTUATOR_NAMES: Final[tuple[str, ...]] = tuple(
    f"{leg}_{kind}" for leg in LEG_NAMES for kind in JOINT_KINDS
)
HOME_KEY: Final[str] = "home"

# Planar mode ("not legged physics"): these replace the freejoint; see sim/go1/model.py.
PLANAR_JOINTS: Final[tuple[str, ...]] = ("planar_x", "planar_y", "planar_yaw")
PLANAR_ACTUATORS: Final[tuple[str, ...]] = ("planar_vx", "planar_vy", "planar_wz")

# --- sensors (all on IMU_SITE, trunk frame) ---
SENSOR_QUAT: Final[str] = "imu_quat"  # framequat, world-from-trunk, (w, x, y, z)
SENSOR_GYRO: Final[str] = "imu_gyro"  # rad/s, trunk frame
SENSOR_ACC: Final[str] = "imu_acc"  # m/s^2, trunk frame (includes -gravity)
SENSOR_VEL: Final[str] = "imu_vel"  # velocimeter, m/s, trunk frame

# --- published figures (Unitree Go1 URDF / datasheet) ---
HIP_OFFSETS_XY: Final[dict[str, tuple[float, float]]] = {
    "FR": (0.1881, -0.04675),
    "FL": (0.1881, 0.04675),
    "RR": (-0.1881, -0.04675),
    "RL": (-0.1881, 0.04675),
}  # hip-joint position in the trunk frame, m
THIGH_OFFSET_Y: Final[float] = 0.08  # hip-to-thigh lateral offset, m (+ left legs, - right)
THIGH_LENGTH: Final[float] = 0.213  # m
CALF_LENGTH: Final[float] = 0.213  # m (knee to foot-sphere centre)
FOOT_RADIUS: Final[float] = 0.02  # m
TORQUE_LIMITS: Final[dict[str, float]] = {"hip": 23.7, "thigh": 23.7, "calf": 35.55}  # N m
# No-load joint speeds, rad/s: the URDF's joint velocity limits (go1_description, <limit velocity>).
JOINT_SPEED_LIMITS: Final[dict[str, float]] = {"hip": 30.1, "thigh": 30.1, "calf": 20.06}
HOME_JOINT_ANGLES: Final[tuple[float, float, float]] = (0.0, 0.9, -1.8)  # hip, thigh, calf, rad
HOME_TRUNK_HEIGHT: Final[float] = 0.285  # m, trunk origin above the floor in the home pose

# --- geom groups ---
ROBOT_GEOM_GROUP: Final[int] = 3  # every robot geom; the LiDAR excludes this group
WORLD_GEOM_GROUP: Final[int] = 0  # floor, obstacles and walls

# --- collision bits -------------------------------------------------------------------------
# MuJoCo tests a geom pair (a, b) if (a.contype & b.conaffinity) or (b.contype & a.conaffinity).
#   bit 0 (value 1): obstacles & walls
#   bit 1 (value 2): floor
# Robot geoms are passive (contype 0), so two robot geoms never collide:
#   robot non-foot geoms: contype 0, conaffinity 1      -> collide with obstacles/walls only
#   robot feet:           contype 0, conaffinity 1 | 2  -> collide with obstacles/walls and floor
# World geoms (built by the arena engineer, geom group 0):
#   obstacles & walls:    contype 1, conaffinity 1      -> hit every robot geom
#   floor:                contype 2, conaffinity 0      -> hits only the feet
# Resulting pairs: floor<->foot yes; obstacle<->any robot geom yes; robot<->robot no;
# floor<->non-foot robot geom no; floor<->obstacle no (both static anyway).
# In planar mode the feet use conaffinity 1 (they float at the home height, no floor contact).
BIT_OBSTACLE: Final[int] = 1
BIT_FLOOR: Final[int] = 2
ROBOT_CONTYPE: Final[int] = 0
ROBOT_CONAFFINITY: Final[int] = BIT_OBSTACLE
FOOT_CONTYPE: Final[int] = 0
FOOT_CONAFFINITY: Final[int] = BIT_OBSTACLE | BIT_FLOOR
OBSTACLE_CONTYPE: Final[int] = BIT_OBSTACLE
OBSTACLE_CONAFFINITY: Final[int] = BIT_OBSTACLE
FLOOR_CONTYPE: Final[int] = BIT_FLOOR
FLOOR_CONAFFINITY: Final[int] = 0
