"""Model revisions of the Go1: ``legacy`` (go1.xml as shipped, every earlier result) and
``menagerie_2024`` (its inertials and rotor inertia corrected to the published figures).

Published figures (only the numbers, not the files): MuJoCo Menagerie ``unitree_go1/go1.xml``
(google-deepmind/mujoco_menagerie, commit 28ffb48) and Unitree's ``go1_description`` URDF
(unitreerobotics/unitree_ros, commit 2e88773). Each correction, and why:

* Hip COM y offset: go1.xml puts the FR hip's COM at y = -0.008752 (outboard, away from the
  body); the URDF (+0.00074) and Menagerie (+0.00762615) both put it inboard. The sign was
  mirrored the wrong way; Menagerie's value is taken with its mass.
* Trunk COM: Menagerie and the URDF agree on (0.0223, 0.002, -0.0005); go1.xml has
  (0.011611, 0.004437, 0.000108), 11 mm further back, which shifts the load to the rear legs.
* Thigh inertia: go1.xml dropped the products of inertia, claiming each < 5 % of the
  principal terms; Menagerie's thigh has |iyz| = 0.000611 against izz = 0.000817 (75 %), so
  the full tensor (principal axes + quat) is taken for every link.
* Link masses: Menagerie's hip 0.68 kg and thigh 1.009 kg give 12.74 kg in all; go1.xml's
  (the URDF's 0.591 / 0.92 kg) give 12.03 kg. Menagerie's total is the later figure.
* Rotor inertia (armature): Menagerie 0.01 kg m^2 on every joint; go1.xml 0.005 on hip and
  thigh (0.01 on the knee). Every motor of the Go1 is the same unit, so one value for all.
* Joint damping and friction loss: Menagerie 2 N m s/rad (abduction 1) and 0.2 N m on every
  joint; go1.xml 0.1 and 0.05, which made the legs far freer than the geared motors are.
* Not taken: Menagerie's foot contact (condim 6, sphere 0.023 m, friction 0.8, its solimp with
  a 1 mm margin) is tuned for impratio 100 and timestep 0.002 s; our walker runs 0.004 s and
  impratio 10 with solref 0.008 (two timesteps, the stable minimum), condim 3 and friction 1.0.
  The foot radius also fixes the IK's stance height (constants.FOOT_RADIUS). So the feet stay.
"""

from __future__ import annotations

from typing import Literal

import mujoco
import numpy as np

from trailblaze.sim.go1 import constants as C

ModelRevision = Literal["legacy", "menagerie_2024"]
"""Which Go1 model: ``menagerie_2024`` (the scenarios' default) or ``legacy`` (go1.xml as
shipped)."""

MENAGERIE_ARMATURE: float = 0.01
"""Rotor inertia of every leg joint in Menagerie's go1.xml, kg m^2."""
MENAGERIE_DAMPING: dict[str, float] = {"hip": 1.0, "thigh": 2.0, "calf": 2.0}
"""Joint damping in Menagerie's go1.xml per joint kind (``constants.JOINT_KINDS``: the
abduction joint is our ``hip``), N m s/rad."""
MENAGERIE_FRICTIONLOSS: float = 0.2
"""Joint friction loss of every leg joint in Menagerie's go1.xml, N m."""
# Menagerie's figures of the FR leg and the trunk: mass [kg], COM [m], principal-axes quat
# (w, x, y, z) and principal inertias [kg m^2]. Other legs are mirror images (below).
MENAGERIE_INERTIALS: dict[str, tuple[float, tuple[float, float, float],
                                     tuple[float, float, float, float],
                                     tuple[float, float, float]]] = {
    "trunk": (5.204, (0.0223, 0.002, -0.0005),
              (-0.00342088, 0.705204, 0.000106698, 0.708996), (0.0716565, 0.0630105, 0.0168101)),
    "hip": (0.68, (-0.0049166, 0.00762615, -8.865e-05),
            (0.507341, 0.514169, 0.495027, 0.482891), (0.000734064, 0.000468438, 0.000398719)),
    "thigh": (1.009, (-0.00304722, 0.019315, -0.0305004),
              (0.65243, -0.0272313, 0.0775126, 0.753383), (0.00478717, 0.00460903, 0.000709268)),
    "calf": (0.195862, (0.00429862, 0.000976676, -0.146197),
             (0.691246, 0.00357467, 0.00511118, 0.722592), (0.00149767, 0.00148468, 3.58427e-05)),
}


def _rot(q: tuple[float, float, float, float]) -> np.ndarray:
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def tensor(quat: tuple[float, float, float, float], diag: tuple[float, float, float],
           ) -> np.ndarray:
    """The 3 x 3 inertia tensor [kg m^2] in the body frame of principal axes ``quat``."""
    r = _rot(quat)
    return r @ np.diag(diag) @ r.T


def leg_inertial(link: str, leg: str) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, COM, inertia tensor) of ``link`` (hip | thigh | calf | trunk) of ``leg``: the FR
    figures mirrored across the xz plane for a left leg and, for the hip, across the yz plane
    for a rear leg (as Menagerie's own left and rear bodies are)."""
    mass, pos, quat, diag = MENAGERIE_INERTIALS[link]
    s = np.ones(3)
    if link in ("hip", "thigh") and leg[1] == "L":
        s[1] = -1.0
    if link == "hip" and leg[0] == "R":
        s[0] = -1.0
    m = np.diag(s)
    return mass, np.asarray(pos) * s, m @ tensor(quat, diag) @ m


def apply_revision(spec: mujoco.MjSpec, revision: ModelRevision) -> None:
    """Set ``revision``'s inertials and rotor inertia on a go1.xml spec (legacy: nothing)."""
    if revision == "legacy":
        return
    if revision != "menagerie_2024":
        raise ValueError(f"unknown model revision {revision!r}")
    bodies = [("trunk", "FR", C.TRUNK_BODY)] + [
        (link, leg, f"{leg}_{link}") for leg in C.LEG_NAMES for link in ("hip", "thigh", "calf")]
    for link, leg, name in bodies:
        mass, pos, inertia = leg_inertial(link, leg)
        vals, vecs = np.linalg.eigh(inertia)
        if np.linalg.det(vecs) < 0:
            vecs[:, 0] = -vecs[:, 0]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, vecs.ravel())
        b = spec.body(name)
        b.mass, b.ipos, b.iquat, b.inertia = mass, pos.tolist(), quat.tolist(), vals.tolist()
        b.explicitinertial = True
    for k, name in enumerate(C.JOINT_NAMES):
        j = spec.joint(name)
        j.armature = MENAGERIE_ARMATURE
        j.damping = [MENAGERIE_DAMPING[C.JOINT_KINDS[k % 3]], 0.0, 0.0]  # linear term only
        j.frictionloss = MENAGERIE_FRICTIONLOSS
