"""The menagerie_2024 model revision against the published Go1 figures; legacy is unchanged.

Figures written here from their sources (numbers only):
* MuJoCo Menagerie ``unitree_go1/go1.xml`` (google-deepmind/mujoco_menagerie @ 28ffb48):
  trunk 5.204 kg, COM (0.0223, 0.002, -0.0005); FR hip 0.68 kg, COM (-0.0049166, 0.00762615,
  -8.865e-05); FR thigh 1.009 kg; calf 0.195862 kg; armature 0.01 on every joint; total
  5.204 + 4 (0.68 + 1.009 + 0.195862) = 12.743448 kg; joint damping 2 (abduction 1),
  friction loss 0.2.
* Unitree ``go1_description/urdf/go1.urdf`` (unitreerobotics/unitree_ros @ 2e88773): trunk
  COM (0.0223, 0.002, -0.0005); FR hip COM (-0.00541, 0.00074, 6e-06) (y > 0: inboard for a
  right leg); FL hip COM y -0.00074.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.model import robot_spec
from trailblaze.sim.go1.revision import tensor

MENAGERIE_TOTAL_KG = 12.743448
MENAGERIE_TRUNK_COM = (0.0223, 0.002, -0.0005)
URDF_TRUNK_COM = (0.0223, 0.002, -0.0005)
MENAGERIE_FR_HIP = (0.68, (-0.0049166, 0.00762615, -8.865e-05))
URDF_FR_HIP_COM_Y = 0.00074
MENAGERIE_ARMATURE = 0.01
MENAGERIE_DAMPING = [1.0, 2.0, 2.0]  # abduction, hip, knee (per leg), N m s/rad
MENAGERIE_FRICTIONLOSS = 0.2  # N m
MENAGERIE_FR_THIGH = (1.009, (0.65243, -0.0272313, 0.0775126, 0.753383),
                      (0.00478717, 0.00460903, 0.000709268))


def _model(revision: str) -> mujoco.MjModel:
    return robot_spec("legged", revision).compile()


def _tensor(m: mujoco.MjModel, body: str) -> np.ndarray:
    b = m.body(body)
    return tensor(tuple(b.iquat), tuple(b.inertia))


def test_menagerie_revision_matches_the_published_figures() -> None:
    m = _model("menagerie_2024")
    trunk = m.body(C.TRUNK_BODY)
    assert m.body_subtreemass[trunk.id] == pytest.approx(MENAGERIE_TOTAL_KG, abs=1e-6)
    np.testing.assert_allclose(trunk.ipos, MENAGERIE_TRUNK_COM, atol=1e-9)
    np.testing.assert_allclose(trunk.ipos, URDF_TRUNK_COM, atol=1e-9)
    mass, com = MENAGERIE_FR_HIP
    assert m.body("FR_hip").mass[0] == pytest.approx(mass)
    np.testing.assert_allclose(m.body("FR_hip").ipos, com, atol=1e-9)
    for leg, side in (("FR", -1), ("FL", 1), ("RR", -1), ("RL", 1)):  # inboard, as the URDF
        y = m.body(f"{leg}_hip").ipos[1]
        assert np.sign(y) == -side == np.sign(-side * URDF_FR_HIP_COM_Y)
    mass, quat, diag = MENAGERIE_FR_THIGH
    assert m.body("FR_thigh").mass[0] == pytest.approx(mass)
    got = _tensor(m, "FR_thigh")
    want = tensor(quat, diag)
    np.testing.assert_allclose(got, want, atol=1e-9)
    assert abs(want[1, 2]) > 0.5 * want[2, 2]  # the products of inertia are not "< 5 %"
    mirror = np.diag([1.0, -1.0, 1.0])
    np.testing.assert_allclose(_tensor(m, "FL_thigh"), mirror @ want @ mirror, atol=1e-9)
    np.testing.assert_allclose(m.dof_armature[6:], MENAGERIE_ARMATURE)
    np.testing.assert_allclose(m.dof_damping[6:], MENAGERIE_DAMPING * 4)  # abduction 1, else 2
    np.testing.assert_allclose(m.dof_frictionloss[6:], MENAGERIE_FRICTIONLOSS)


def test_legacy_is_go1_xml_as_shipped() -> None:
    m = _model("legacy")
    assert m.body_subtreemass[m.body(C.TRUNK_BODY).id] == pytest.approx(12.0316, abs=1e-4)
    assert m.body("FR_hip").ipos[1] < 0  # the outboard sign menagerie_2024 corrects
    np.testing.assert_allclose(m.dof_armature[6:9], [0.005, 0.005, 0.01])
    np.testing.assert_allclose(m.dof_damping[6:], 0.1)
    np.testing.assert_allclose(m.dof_frictionloss[6:], 0.05)


def test_the_corrected_model_is_the_scenarios_default() -> None:
    from trailblaze.sim.scenario.model import Robot
    assert Robot().model_revision == "menagerie_2024"


@pytest.mark.parametrize("revision", ["legacy", "menagerie_2024"])
def test_foot_contacts_are_the_argued_ones(revision: str) -> None:
    """Both revisions keep the feet revision.py argues for against Menagerie's (condim 6,
    friction 0.8, timestep 0.002): condim 3, solref 0.008 = two 0.004 s steps, friction 1.0,
    elliptic cones, impratio 10, the 0.02 m sphere the IK's stance height assumes."""
    m = _model(revision)
    for leg in C.LEG_NAMES:
        g = m.geom(f"{leg}_foot")
        assert int(g.condim[0]) == 3
        assert g.solref[0] == pytest.approx(2 * m.opt.timestep) and m.opt.timestep == 0.004
        assert g.friction[0] == pytest.approx(1.0) and int(g.priority[0]) == 1
        assert g.size[0] == pytest.approx(C.FOOT_RADIUS)
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and m.opt.impratio == 10.0
