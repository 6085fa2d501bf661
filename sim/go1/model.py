"""Go1-like robot MjSpec in legged or planar mode, attaching it to a world and placing it."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from trailblaze.contracts import Locomotion
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.description import GO1, RobotDescription
from trailblaze.sim.go1.revision import ModelRevision, apply_revision

if TYPE_CHECKING:
    from trailblaze.sim.go1.custom import RobotSource

RobotMode = Locomotion
"""How the robot moves: ``legged`` (real leg physics) or ``planar`` (velocity servos)."""

# Planar mode velocity servos: force = kv (ctrl - qdot), clamped. World-frame x/y, yaw rate.
PLANAR_KV_XY: float = 400.0  # N s/m (trunk+legs 12 kg -> 0.03 s velocity time constant)
PLANAR_KV_YAW: float = 40.0  # N m s/rad
PLANAR_FORCE_XY: float = 300.0  # N, so obstacles can push the robot back
PLANAR_TORQUE_YAW: float = 60.0  # N m

# Physics options the controller is tuned for (also set in go1.xml for standalone loading).
SIM_TIMESTEP_S: float = 0.004  # s; feet solref 0.008 = 2 timesteps (the safe minimum)
SIM_IMPRATIO: float = 10.0  # high impratio + elliptic cones: feet do not slip at 0.5 m/s


def _yaw_quat(yaw: float) -> list[float]:
    """Unit quaternion (w, x, y, z) for a rotation of `yaw` rad about world z."""
    return [math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0)]


def _pitch_quat(angle: float) -> list[float]:
    """Unit quaternion (w, x, y, z) for a rotation of `angle` rad about the local y axis."""
    return [math.cos(angle / 2.0), 0.0, math.sin(angle / 2.0), 0.0]


def robot_spec(mode: RobotMode = "legged", revision: ModelRevision = "menagerie_2024",
               ) -> mujoco.MjSpec:
    """Load go1.xml as an MjSpec, with ``revision``'s inertials (``sim.go1.revision``); see
    ``robot_spec_described``."""
    return robot_spec_described(mode, revision)[0]


def robot_spec_described(mode: RobotMode = "legged", revision: ModelRevision = "menagerie_2024",
                         source: RobotSource | None = None,
                         ) -> tuple[mujoco.MjSpec, RobotDescription]:
    """The robot as an MjSpec and its description: go1.xml with ``revision``'s inertials
    (``sim.go1.revision``), or with ``source`` a user's quadruped MJCF in the harness's names
    (``sim.go1.custom``; ``revision`` concerns the Go1 only).

    legged: the trunk has a freejoint and 12 torque-limited PD actuators (real legged physics).
    planar: NOT LEGGED PHYSICS. The freejoint and leg joints are removed, the legs are frozen
    in the home pose, and the trunk rides on actuated world-frame joints planar_x / planar_y
    (slides, m) and planar_yaw (hinge, rad) at the fixed home height, driven by velocity
    servos (ctrl: vx, vy in m/s world frame, yaw rate rad/s). Feet do not touch the floor;
    every robot geom still collides with obstacles.
    """
    if source is None:
        spec, desc = mujoco.MjSpec.from_file(str(C.GO1_XML)), GO1
        apply_revision(spec, revision)
    else:
        from trailblaze.sim.go1.custom import robot_spec_from_file

        spec, desc = robot_spec_from_file(source)
        apply_sim_options(spec)  # the file's own options would conflict at attach
    if mode == "legged":
        return spec, desc
    if mode != "planar":
        raise ValueError(f"unknown robot mode {mode!r}")
    for name in C.ACTUATOR_NAMES:
        spec.delete(spec.actuator(name))
    for key in list(spec.keys):
        spec.delete(key)
    home = dict(zip(C.JOINT_KINDS, desc.home_joint_angles, strict=True))
    for leg in C.LEG_NAMES:
        for kind in C.JOINT_KINDS:
            spec.delete(spec.joint(f"{leg}_{kind}_joint"))
        if home["hip"] != 0.0:
            raise NotImplementedError("planar mode assumes a zero home abduction angle")
        spec.body(f"{leg}_thigh").quat = _pitch_quat(home["thigh"])
        spec.body(f"{leg}_calf").quat = _pitch_quat(home["calf"])
        spec.geom(f"{leg}_foot").conaffinity = C.BIT_OBSTACLE
    trunk = spec.body(C.TRUNK_BODY)
    spec.delete(spec.joint(C.ROOT_JOINT))
    slide, hinge = mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE
    for name, kind, axis in zip(
        C.PLANAR_JOINTS, (slide, slide, hinge), ([1, 0, 0], [0, 1, 0], [0, 0, 1]), strict=True
    ):
        trunk.add_joint(
            name=name, type=kind, axis=axis, damping=0.0, armature=0.0, frictionloss=0.0
        )
    gains = (PLANAR_KV_XY, PLANAR_KV_XY, PLANAR_KV_YAW)
    limits = (PLANAR_FORCE_XY, PLANAR_FORCE_XY, PLANAR_TORQUE_YAW)
    for act, joint, kv, lim in zip(C.PLANAR_ACTUATORS, C.PLANAR_JOINTS, gains, limits, strict=True):
        a = spec.add_actuator(name=act, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        a.gainprm[0] = kv
        a.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        a.biasprm[0:3] = [0.0, 0.0, -kv]
        a.forcelimited = 1
        a.forcerange = [-lim, lim]
    # The frozen legs become frames of the trunk: one body, cheaper collision broad-phase.
    spec.fuse_static()
    return spec, desc


def apply_sim_options(world_spec: mujoco.MjSpec) -> None:
    """Set the physics options the controller is tuned for on a world spec (in place).

    timestep SIM_TIMESTEP_S, implicitfast integrator (implicit actuator damping), elliptic
    friction cones, impratio SIM_IMPRATIO. Matching go1.xml avoids attach option conflicts.
    """
    world_spec.option.timestep = SIM_TIMESTEP_S
    world_spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    world_spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    world_spec.option.impratio = SIM_IMPRATIO


def attach_robot(
    world_spec: mujoco.MjSpec,
    mode: RobotMode = "legged",
    x: float = 0.0,
    y: float = 0.0,
    yaw: float = 0.0,
    prefix: str = "",
    revision: ModelRevision = "menagerie_2024",
    source: RobotSource | None = None,
) -> RobotDescription:
    """Attach a fresh robot of `mode` (model `revision`; ``source``: a user's quadruped file
    instead of the Go1) to `world_spec.worldbody`, element names `prefix` + name; returns the
    robot's description.

    Also calls apply_sim_options(world_spec). The spec pose is (x, y) [world, m] and, in legged
    mode, heading `yaw` [rad]; planar joints are world-aligned, so in planar mode the heading
    is set by place_robot. Call place_robot after every mj_resetData to get the home pose.
    """
    apply_sim_options(world_spec)
    child, desc = robot_spec_described(mode, revision, source)
    quat = _yaw_quat(yaw) if mode == "legged" else [1.0, 0.0, 0.0, 0.0]
    frame = world_spec.worldbody.add_frame(pos=[x, y, 0.0], quat=quat)
    frame.attach_body(child.body(C.TRUNK_BODY), prefix, "")
    return desc


def robot_mode(model: mujoco.MjModel, prefix: str = "") -> RobotMode:
    """Detect the mode of the robot named with `prefix` in a compiled model."""
    jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, prefix + C.ROOT_JOINT)
    return "legged" if jid >= 0 else "planar"


def place_robot(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    x: float,
    y: float,
    yaw: float,
    prefix: str = "",
    ground_z: float = 0.0,
    robot: RobotDescription = GO1,
) -> None:
    """Put the robot at world (x, y) [m] with heading yaw [rad], legs in the home pose, at rest.

    ``ground_z`` [m]: the ground's height under the feet (legged: the trunk goes that much
    higher; uneven ground: its highest point under the body, so the feet start above it).

    legged: trunk at the home height, leg joints and their actuator targets at the home
    angles (``robot``'s: the Go1's HOME_TRUNK_HEIGHT and HOME_JOINT_ANGLES by default).
    planar: planar joint positions relative to the trunk's compiled position (the attach
    frame); the trunk's parent must be the world body. Runs mj_forward.
    """
    mode = robot_mode(model, prefix)
    if mode == "legged":
        jnt = model.joint(prefix + C.ROOT_JOINT)
        qa, va = int(jnt.qposadr[0]), int(jnt.dofadr[0])
        data.qpos[qa : qa + 7] = [x, y, robot.home_trunk_height + ground_z, *_yaw_quat(yaw)]
        data.qvel[va : va + 6] = 0.0
        for i, name in enumerate(C.JOINT_NAMES):
            j = model.joint(prefix + name)
            angle = robot.home_joint_angles[i % 3]
            data.qpos[int(j.qposadr[0])] = angle
            data.qvel[int(j.dofadr[0])] = 0.0
            data.ctrl[model.actuator(prefix + C.ACTUATOR_NAMES[i]).id] = angle
    else:
        base = model.body(prefix + C.TRUNK_BODY).pos
        for name, value in zip(C.PLANAR_JOINTS, (x - base[0], y - base[1], yaw), strict=True):
            j = model.joint(prefix + name)
            data.qpos[int(j.qposadr[0])] = value
            data.qvel[int(j.dofadr[0])] = 0.0
        for name in C.PLANAR_ACTUATORS:
            data.ctrl[model.actuator(prefix + name).id] = 0.0
    if model.na:
        data.act[:] = 0.0
    mujoco.mj_forward(model, data)


def flat_world_spec(mode: RobotMode = "legged", prefix: str = "") -> mujoco.MjSpec:
    """A plain floor world (MjSpec, floor bits per go1_constants) with the robot attached at 0."""
    world = mujoco.MjSpec()
    world.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 0.05],
        contype=C.FLOOR_CONTYPE,
        conaffinity=C.FLOOR_CONAFFINITY,
        group=C.WORLD_GEOM_GROUP,
        friction=[1.0, 0.02, 0.01],
    )
    attach_robot(world, mode, 0.0, 0.0, 0.0, prefix)
    return world


def trunk_pose(model: mujoco.MjModel, data: mujoco.MjData, prefix: str = "") -> np.ndarray:
    """World pose of the trunk as (x, y, z, yaw) [m, m, m, rad], from xpos/xmat."""
    body = data.body(prefix + C.TRUNK_BODY)
    mat = body.xmat
    return np.array([body.xpos[0], body.xpos[1], body.xpos[2], math.atan2(mat[3], mat[0])])
