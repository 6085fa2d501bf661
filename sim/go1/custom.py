"""Any 12-joint quadruped MJCF as the harness's robot (``robot.model: path/to/robot.xml``).

The layout MuJoCo Menagerie uses: a floating base (a body with a freejoint), four legs FR, FL,
RR, RL of abduction / hip / knee hinge joints (abduction about the trunk's x axis, hip and knee
about y, legs straight down at zero angles), a foot geom or site at the end of each calf.
Names where they differ come from ``robot.legs``; the defaults are Menagerie's
(``FR_hip_joint``, ``FR_thigh_joint``, ``FR_calf_joint``, foot ``FR`` or ``FR_foot``).

``robot_spec_from_file`` turns the file into the robot the harness drives, in a copy of its
MjSpec (the file is not changed):

* The base body, its freejoint, the legs' bodies, joints and feet get the shipped Go1's names
  (``sim/go1/constants.py``), so every part of the harness finds them.
* Its actuators (position, motor or any other) are removed and replaced by the harness's own
  torque-limited joint PD (the walker writes the gains), limited to the file's torque: a motor
  actuator's ctrlrange times its gear, else its forcerange, else the joint's
  actuatorfrcrange. Its sensors, keyframes, contact pairs and excludes are removed; the IMU
  site and sensors, the LiDAR site (``robot.lidar_mount``) are added.
* Every geom goes to the robot geom group with the harness's collision bits; geoms with
  contype and conaffinity 0 stay visual; the feet get the shipped Go1's foot contact (it is
  tuned for the harness's timestep). A foot given as a site gets a 0.02 m sphere there.
* Geoms whose mesh file is missing are dropped (with the mesh), so a model without its
  meshes loads with its primitive collision geoms.

A file that does not fit (not 12 hinge joints in four legs, a name that is not there, axes
that are not abduction x / hip and knee y) is a ``RobotFileError`` naming the scenario field.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.description import RobotDescription, derived

FOOT_SITE_RADIUS: float = 0.02
"""Radius of the sphere added where a foot is given as a site, m."""
AXIS_TOL: float = 0.05
"""Largest deviation of a joint axis from its expected direction (unit vector)."""
OFF_AXIS_TOL_M: float = 0.01
"""Largest offset of a knee or foot off the leg's straight line, m (the IK ignores it)."""


@dataclass(frozen=True)
class LegMap:
    """One leg's names in the file: the abduction, hip and knee joints and the foot."""

    joints: tuple[str, str, str]
    foot: str | None = None


@dataclass(frozen=True)
class RobotSource:
    """A quadruped MJCF file and how to read it (the scenario's ``robot`` section)."""

    path: Path
    legs: dict[str, LegMap] = field(default_factory=dict)
    lidar_body: str | None = None
    """Body the LiDAR is mounted on (None: the base)."""
    lidar_offset: tuple[float, float, float] = (0.0, 0.0, 0.1)


class RobotFileError(ValueError):
    """A robot.model file that does not fit; ``field`` names the scenario field."""

    def __init__(self, field_name: str, message: str) -> None:
        super().__init__(f"{field_name}: {message}")
        self.field = field_name
        self.message = message


def _err(fld: str, msg: str) -> RobotFileError:
    return RobotFileError(fld, msg)


def resolve_model_path(model: str, base: Path | None) -> Path:
    """``robot.model`` as a file: absolute, else from the working directory, else from the
    scenario file's folder ``base``."""
    p = Path(model).expanduser()
    if p.is_absolute() or p.exists() or base is None:
        return p
    return base / p


def _load(path: Path) -> mujoco.MjSpec:
    if not path.is_file():
        raise _err("robot.model", f"no such MJCF file {str(path)!r} (go1, or a path to a "
                   "12-joint quadruped .xml)")
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as err:  # MuJoCo's parse error, one line
        raise _err("robot.model", f"cannot read {str(path)!r}: "
                   f"{str(err).splitlines()[0] if str(err) else type(err).__name__}") from None


def _drop_missing_meshes(spec: mujoco.MjSpec, path: Path) -> int:
    """Delete geoms (and meshes) whose mesh file is absent; how many geoms went."""
    folder = path.parent / (spec.meshdir or "")
    # A mesh without a name is named after its file (MuJoCo's rule).
    missing = {m.name or Path(m.file).stem for m in spec.meshes
               if m.file and not (folder / m.file).is_file() and not Path(m.file).is_file()}
    dropped = 0
    for g in list(spec.geoms):
        if g.type == mujoco.mjtGeom.mjGEOM_MESH and g.meshname in missing:
            spec.delete(g)
            dropped += 1
    for m in list(spec.meshes):
        if (m.name or Path(m.file).stem) in missing:
            spec.delete(m)
    folder_t = path.parent / (spec.texturedir or "")
    gone = {t.name or Path(t.file).stem for t in spec.textures
            if t.file and not (folder_t / t.file).is_file()}
    for t in list(spec.textures):
        if (t.name or Path(t.file).stem) in gone:
            spec.delete(t)
    if gone:
        for mat in spec.materials:
            mat.textures = ["" if t in gone else t for t in mat.textures]
    return dropped


def _base_body(spec: mujoco.MjSpec) -> mujoco.MjsBody:
    free = [j for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_FREE]
    if len(free) != 1:
        raise _err("robot.model", f"needs one floating base (a body with a freejoint), found "
                   f"{len(free)} freejoints")
    return free[0].parent


def _leg_names(spec: mujoco.MjSpec, source: RobotSource) -> dict[str, LegMap]:
    """Each leg's joint and foot names: ``robot.legs`` where given, else Menagerie's."""
    joints = {j.name for j in spec.joints}
    geoms = {g.name for g in spec.geoms}
    sites = {s.name for s in spec.sites}
    hinges = [j for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE]
    if len(hinges) != 12 or len(spec.joints) != 13:
        raise _err("robot.model", f"needs 12 hinge joints and the freejoint, found "
                   f"{len(hinges)} hinge of {len(spec.joints)} joints")
    unknown = sorted(set(source.legs) - set(C.LEG_NAMES))
    if unknown:
        raise _err("robot.legs", f"unknown leg {unknown[0]!r}; one of {', '.join(C.LEG_NAMES)}")
    out = {}
    for leg in C.LEG_NAMES:
        given = source.legs.get(leg)
        names = given.joints if given else tuple(f"{leg}_{k}_joint" for k in C.JOINT_KINDS)
        for kind, name in zip(("abduction", "hip", "knee"), names, strict=True):
            if name not in joints:
                fld = f"robot.legs.{leg}.joints" if given else "robot.legs"
                raise _err(fld, f"no joint {name!r} ({kind}) in the model; its hinge joints: "
                           f"{', '.join(j.name for j in hinges)}")
        foot = given.foot if given and given.foot else None
        if foot is None:
            foot = next((n for n in (leg, f"{leg}_foot") if n in geoms or n in sites), None)
        if foot is None:
            foot = _unnamed_foot(spec, names[2], leg)
        elif foot not in geoms and foot not in sites:
            raise _err(f"robot.legs.{leg}.foot", f"no geom or site {foot!r} in the model")
        out[leg] = LegMap(tuple(names), foot)  # type: ignore[arg-type]
    used = [n for m in out.values() for n in m.joints]
    if len(set(used)) != 12:
        raise _err("robot.legs", "names the same joint for two places")
    return out


def _unnamed_foot(spec: mujoco.MjSpec, knee: str, leg: str) -> str:
    """Name the lowest collision sphere of the knee's body ``{leg}_foot`` (Menagerie's A1
    leaves its feet unnamed); its name."""
    body = spec.joint(knee).parent
    spheres = [g for g in body.geoms if g.type == mujoco.mjtGeom.mjGEOM_SPHERE
               and (g.contype or g.conaffinity)]
    if not spheres:
        raise _err(f"robot.legs.{leg}.foot", f"no foot geom or site {leg!r} or '{leg}_foot', "
                   f"and no collision sphere in the body of {knee!r}; name the foot")
    foot = min(spheres, key=lambda g: float(g.pos[2]))
    if foot.name:
        return foot.name
    _free_name(spec, "geom", f"{leg}_foot", None)
    foot.name = f"{leg}_foot"
    return foot.name


def _geometry(spec: mujoco.MjSpec, base: str, legs: dict[str, LegMap]
              ) -> tuple[np.ndarray, np.ndarray, float, float, float, np.ndarray, float,
                         mujoco.MjModel]:
    """(hip positions, l1, thigh, calf, foot radius, torque limits, mass, the compiled file)
    from the compiled file at its zero pose, base at the origin."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            model = spec.compile()
        except Exception as err:
            raise _err("robot.model", f"does not compile: {str(err).splitlines()[0]}") from None
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    jfree = next(j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE)
    a = int(model.jnt_qposadr[jfree])
    data.qpos[a:a + 7] = [0, 0, 0, 1, 0, 0, 0]
    mujoco.mj_kinematics(model, data)
    bid = model.body(base).id
    rot, org = data.xmat[bid].reshape(3, 3), data.xpos[bid]

    def local(p: np.ndarray) -> np.ndarray:
        return rot.T @ (p - org)

    hips, l1, lts, lcs, radii = [], [], [], [], []
    limits = np.zeros(12)
    expect = (np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 1.0, 0]))
    for i, leg in enumerate(C.LEG_NAMES):
        m = legs[leg]
        ids = [model.joint(n).id for n in m.joints]
        anchors = [local(data.xanchor[j]) for j in ids]
        for j, e, name in zip(ids, expect, m.joints, strict=True):
            axis = rot.T @ data.xaxis[j]
            if min(np.linalg.norm(axis - e), np.linalg.norm(axis + e)) > AXIS_TOL:
                raise _err(f"robot.legs.{leg}.joints", f"joint {name!r} turns about "
                           f"{np.round(axis, 3).tolist()} in the base frame; the layout needs "
                           "abduction about x, hip and knee about y")
            body = model.jnt_bodyid[j]
            if not np.allclose(model.body_quat[body], [1, 0, 0, 0], atol=1e-6):
                raise _err(f"robot.legs.{leg}.joints", f"the body of joint {name!r} is rotated "
                           "against its parent; the layout needs leg bodies aligned with the base")
        if m.foot in {model.geom(g).name for g in range(model.ngeom)}:
            g = model.geom(m.foot).id
            foot, radius = local(data.geom_xpos[g]), float(model.geom_size[g, 0])
        else:
            s = model.site(m.foot).id
            foot, radius = local(data.site_xpos[s]), FOOT_SITE_RADIUS
        hip, thigh, knee = anchors
        off = [abs(thigh[0] - hip[0]), abs(thigh[2] - hip[2]), abs(knee[0] - thigh[0]),
               abs(knee[1] - thigh[1]), abs(foot[0] - knee[0]), abs(foot[1] - knee[1])]
        if max(off) > OFF_AXIS_TOL_M:
            raise _err(f"robot.legs.{leg}", f"knee or foot {max(off):.3f} m off the leg's "
                       f"straight line at zero angles (at most {OFF_AXIS_TOL_M} m)")
        hips.append(hip)
        l1.append(thigh[1] - hip[1])
        lts.append(thigh[2] - knee[2])
        lcs.append(knee[2] - foot[2])
        radii.append(radius)
        for k, j in enumerate(ids):
            limits[3 * i + k] = _torque_limit(model, j, m.joints[k], leg)
    if min(lts + lcs) <= 0.02:
        raise _err("robot.legs", "thigh and calf must point down (knee below hip, foot below "
                   "knee at zero angles)")
    mass = float(model.body_subtreemass[bid])
    return (np.array(hips), np.array(l1), float(np.mean(lts)), float(np.mean(lcs)),
            float(np.mean(radii)), limits, mass, model)


def _torque_limit(model: mujoco.MjModel, j: int, name: str, leg: str) -> float:
    """The joint's torque limit [N m] from the file's actuators, else its actuatorfrcrange."""
    found = []
    for a in range(model.nu):
        if (model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT
                or model.actuator_trnid[a, 0] != j):
            continue
        gear = abs(float(model.actuator_gear[a, 0])) or 1.0
        motor = (model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE)
        if model.actuator_forcelimited[a]:
            found.append(float(np.max(np.abs(model.actuator_forcerange[a]))) * gear)
        if motor and model.actuator_ctrllimited[a]:
            found.append(float(np.max(np.abs(model.actuator_ctrlrange[a]))) * gear)
    if model.jnt_actfrclimited[j]:
        found.append(float(np.max(np.abs(model.jnt_actfrcrange[j]))))
    if not found:
        raise _err(f"robot.legs.{leg}.joints", f"no torque limit for joint {name!r}: give it an "
                   "actuator with ctrlrange / forcerange, or actuatorfrcrange")
    return min(found)


def _free_name(spec: mujoco.MjSpec, kind: str, name: str, keep: object) -> None:
    """Rename an element of ``kind`` called ``name`` that is not ``keep`` out of the way."""
    el = getattr(spec, kind)(name)
    if el is not None and el != keep:
        el.name = f"{name}__file"


def _rename(spec: mujoco.MjSpec, kind: str, el: object, name: str) -> None:
    _free_name(spec, kind, name, el)
    el.name = name  # type: ignore[attr-defined]


def robot_spec_from_file(source: RobotSource) -> tuple[mujoco.MjSpec, RobotDescription]:
    """The file's robot in the harness's names and conventions, and its description."""
    path = source.path
    spec = _load(path)
    _drop_missing_meshes(spec, path)
    base = _base_body(spec)
    legs = _leg_names(spec, source)
    lidar_body = source.lidar_body or base.name
    if spec.body(lidar_body) is None:
        raise _err("robot.lidar_mount.body", f"no body {lidar_body!r} in the model")
    hips, l1, lt, lc, radius, limits, mass, model = _geometry(spec, base.name, legs)
    desc = derived(path.stem, hips, l1, lt, lc, radius, limits, mass, str(path))
    for el in list(spec.actuators) + list(spec.sensors) + list(spec.keys) + list(
            spec.pairs) + list(spec.excludes) + list(spec.equalities) + list(spec.tendons):
        spec.delete(el)
    lidar_el = spec.body(lidar_body)
    _rename(spec, "body", base, C.TRUNK_BODY)
    # Level, at the home height: planar mode rides there (legged: the freejoint places it).
    base.pos, base.quat = [0.0, 0.0, desc.home_trunk_height], [1.0, 0.0, 0.0, 0.0]
    _rename(spec, "joint", next(j for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_FREE),
            C.ROOT_JOINT)
    feet = []
    for leg in C.LEG_NAMES:
        m = legs[leg]
        for kind, name in zip(C.JOINT_KINDS, m.joints, strict=True):
            j = spec.joint(name)
            _rename(spec, "joint", j, f"{leg}_{kind}_joint")
            _rename(spec, "body", j.parent, f"{leg}_{kind}")
        geom = spec.geom(m.foot)
        if geom is None:  # a site: a sphere there
            site = spec.site(m.foot)
            geom = site.parent.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=list(site.pos),
                                        size=[FOOT_SITE_RADIUS, 0, 0])
        feet.append((leg, geom))
    for g in spec.geoms:
        visual = g.contype == 0 and g.conaffinity == 0
        g.group = C.ROBOT_GEOM_GROUP
        g.contype, g.conaffinity = C.ROBOT_CONTYPE, 0 if visual else C.ROBOT_CONAFFINITY
    for leg, geom in feet:
        _rename(spec, "geom", geom, f"{leg}_foot")
        geom.contype, geom.conaffinity = C.FOOT_CONTYPE, C.FOOT_CONAFFINITY
        geom.condim, geom.priority, geom.margin, geom.gap = 3, 1, 0.0, 0.0
        geom.friction = [1.0, 0.02, 0.01]
        geom.solref = [0.008, 1.0]
        geom.solimp = [0.95, 0.99, 0.001, 0.5, 2.0]
        _free_name(spec, "site", f"{leg}_foot", None)
        geom.parent.add_site(name=f"{leg}_foot", pos=list(geom.pos), group=C.ROBOT_GEOM_GROUP,
                             size=[radius * 1.05, 0, 0], type=mujoco.mjtGeom.mjGEOM_SPHERE)
    trunk = spec.body(C.TRUNK_BODY)
    for name in (C.IMU_SITE, C.LIDAR_SITE):
        _free_name(spec, "site", name, None)
    trunk.add_site(name=C.IMU_SITE, pos=[0, 0, 0], group=C.ROBOT_GEOM_GROUP, size=[0.01, 0, 0])
    lidar_el.add_site(name=C.LIDAR_SITE, pos=list(source.lidar_offset), group=C.ROBOT_GEOM_GROUP,
                      size=[0.01, 0, 0])
    site = C.IMU_SITE
    spec.add_sensor(name=C.SENSOR_QUAT, type=mujoco.mjtSensor.mjSENS_FRAMEQUAT,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
    for name, kind in ((C.SENSOR_GYRO, mujoco.mjtSensor.mjSENS_GYRO),
                       (C.SENSOR_ACC, mujoco.mjtSensor.mjSENS_ACCELEROMETER),
                       (C.SENSOR_VEL, mujoco.mjtSensor.mjSENS_VELOCIMETER)):
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
    for k, (act, jname) in enumerate(zip(C.ACTUATOR_NAMES, C.JOINT_NAMES, strict=True)):
        a = spec.add_actuator(name=act, target=jname, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        a.gainprm[0] = 60.0
        a.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        a.biasprm[0:3] = [0.0, -60.0, -2.0]
        a.forcelimited = 1
        a.forcerange = [-desc.torque_limits[k], desc.torque_limits[k]]
        a.ctrllimited = 0
    for leg in C.LEG_NAMES:
        for k, name in enumerate(legs[leg].joints):
            j, q = model.joint(name).id, desc.home_joint_angles[k]
            lo, hi = model.jnt_range[j]
            if model.jnt_limited[j] and not (lo - 1e-9 <= q <= hi + 1e-9):
                raise _err(f"robot.legs.{leg}.joints", f"the home pose puts {name!r} at "
                           f"{q:.3f} rad, outside its range [{lo:.3f}, {hi:.3f}]")
    if not math.isfinite(desc.home_trunk_height) or desc.home_trunk_height <= 0:
        raise _err("robot.model", "the home pose does not stand the base above the ground")
    return spec, desc
