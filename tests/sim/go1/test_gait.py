"""Tests of the leg kinematics and the trot gait generator."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1 import ik as leg_ik
from trailblaze.sim.go1.gait import GaitParams, TrotGait

L1 = leg_ik.LEG_SIDE * C.THIGH_OFFSET_Y


def _random_q(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack(
        [rng.uniform(-0.6, 0.6, n), rng.uniform(0.0, 1.8, n), rng.uniform(-2.6, -1.0, n)]
    )


def test_ik_inverts_fk() -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = _random_q(rng, 4)
        p = leg_ik.forward(q, L1)
        np.testing.assert_allclose(leg_ik.inverse(p, L1), q, atol=1e-9)
        for i in range(4):
            np.testing.assert_allclose(leg_ik.inverse_leg(*p[i], float(L1[i])), q[i], atol=1e-9)


def test_fk_matches_mujoco() -> None:
    model = mujoco.MjModel.from_xml_path(str(C.GO1_XML))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(2)
    q = _random_q(rng, 4)
    for i, name in enumerate(C.JOINT_NAMES):
        data.qpos[model.joint(name).qposadr[0]] = q.ravel()[i]
    mujoco.mj_forward(model, data)
    p = leg_ik.forward(q, L1)
    trunk = data.body(C.TRUNK_BODY)
    rot = trunk.xmat.reshape(3, 3)
    for i, site in enumerate(C.FEET_SITES):
        rel = rot.T @ (data.site(site).xpos - trunk.xpos) - leg_ik.HIP_POS[i]
        np.testing.assert_allclose(rel, p[i], atol=1e-9)


def test_jacobian_and_foot_force_torque() -> None:
    rng = np.random.default_rng(3)
    q = _random_q(rng, 4)
    jac = leg_ik.jacobian(q, L1)
    eps = 1e-6
    p0 = leg_ik.forward(q, L1)
    for k in range(3):
        dq = np.zeros(3)
        dq[k] = eps
        num = (leg_ik.forward(q + dq, L1) - p0) / eps
        np.testing.assert_allclose(jac[:, :, k], num, atol=1e-5)
    f = rng.normal(size=(4, 3)) * 30.0
    for i in range(4):
        tau = leg_ik.foot_force_torque(*q[i], float(L1[i]), *f[i])
        np.testing.assert_allclose(tau, jac[i].T @ f[i], atol=1e-9)


def test_out_of_reach_target_is_clamped() -> None:
    q = leg_ik.inverse(np.array([[0.0, -0.08, -1.0]]), np.array([-0.08]))
    assert np.all(np.isfinite(q))
    reach = np.linalg.norm(leg_ik.forward(q, np.array([-0.08]))[0, [0, 2]])
    assert reach < C.THIGH_LENGTH + C.CALF_LENGTH


def _run_gait(gait: TrotGait, cmd: tuple[float, float, float], t: float, dt: float) -> list:
    out = []
    for _ in range(round(t / dt)):
        feet = gait.step(dt, cmd, cmd[:2])
        out.append((np.array(feet), list(gait.stance)))
    return out


def test_trot_pairs_duty_and_clearance() -> None:
    params = GaitParams()
    gait = TrotGait(params)
    gait.start()
    dt = 0.002
    hist = _run_gait(gait, (0.4, 0.0, 0.0), 2 * params.period_s, dt)
    stance = np.array([s for _, s in hist])
    z = np.array([f[:, 2] for f, _ in hist])
    # Diagonal pairs move together and alternate with the other pair.
    assert np.array_equal(stance[:, 0], stance[:, 3])
    assert np.array_equal(stance[:, 1], stance[:, 2])
    assert not np.any(stance[:, 0] & stance[:, 1])
    assert stance[:, 0].mean() == pytest.approx(params.duty, abs=0.02)
    lift = z + params.leg_height_m
    assert lift.max() == pytest.approx(params.swing_height_m, abs=1e-3)
    assert np.all(lift[stance] == 0.0)


def test_stance_sweep_and_touchdown_placement() -> None:
    params = GaitParams()
    gait = TrotGait(params)
    gait.start()
    vx = 0.5
    dt = 0.001
    hist = _run_gait(gait, (vx, 0.0, 0.0), 3 * params.period_s, dt)
    x = np.array([f[:, 0] for f, _ in hist])
    stance = np.array([s for _, s in hist])
    # In stance the foot moves backwards at the commanded speed.
    both = stance[1:, 0] & stance[:-1, 0]
    np.testing.assert_allclose(np.diff(x[:, 0])[both] / dt, -vx, rtol=1e-6)
    # Footholds are symmetric about the hip: touchdown at +v T_stance / 2.
    td = np.flatnonzero(stance[1:, 0] & ~stance[:-1, 0]) + 1
    t_stance = params.duty * params.period_s
    np.testing.assert_allclose(x[td, 0], 0.5 * vx * t_stance, atol=2e-3)


def test_yaw_command_rotates_footholds() -> None:
    gait = TrotGait(GaitParams())
    gait.start()
    hist = _run_gait(gait, (0.0, 0.0, 1.0), 0.1, 0.001)
    feet, stance = hist[-1]
    # Positive yaw rate about the trunk origin: the FR stance foot (y < 0) sweeps to -x.
    assert stance[0] and feet[0, 0] < 0.0


def test_stop_puts_all_feet_down_at_nominal_height() -> None:
    params = GaitParams()
    gait = TrotGait(params)
    gait.start()
    _run_gait(gait, (0.3, 0.1, 0.2), 0.5, 0.004)
    gait.request_stop()
    hist = _run_gait(gait, (0.0, 0.0, 0.0), params.period_s, 0.004)
    feet, stance = hist[-1]
    assert not gait.walking
    assert all(stance)
    np.testing.assert_allclose(feet[:, 2], -params.leg_height_m)
    assert math.isclose(gait.phase % 0.5, 0.0, abs_tol=1e-9) or math.isclose(
        gait.phase % 0.5, 0.5, abs_tol=1e-9
    )
