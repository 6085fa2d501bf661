"""Analytic 3-DoF kinematics (FK, IK, Jacobian) of the Go1-like legs, vectorised over legs."""

from __future__ import annotations

import math

import numpy as np

from trailblaze.sim.go1 import constants as C

L_THIGH: float = C.THIGH_LENGTH
L_CALF: float = C.CALF_LENGTH
# Lateral hip-to-thigh offset per leg (FR, FL, RR, RL), m: + for left legs, - for right.
LEG_SIDE: np.ndarray = np.array([-1.0, 1.0, -1.0, 1.0])
HIP_POS: np.ndarray = np.array([[*C.HIP_OFFSETS_XY[leg], 0.0] for leg in C.LEG_NAMES])


def forward(q: np.ndarray, l1: np.ndarray, lt: float = L_THIGH, lc: float = L_CALF,
            ) -> np.ndarray:
    """Foot-centre position [m] relative to the hip joint, trunk frame.

    q: (n, 3) hip, thigh, calf angles [rad]; l1: (n,) signed lateral offsets [m]; lt / lc:
    thigh and calf lengths [m] (every function here: the Go1's by default, a robot's own from
    its ``RobotDescription``).
    """
    q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2]
    q23 = q2 + q3
    x = -lt * np.sin(q2) - lc * np.sin(q23)
    zp = -lt * np.cos(q2) - lc * np.cos(q23)
    c1, s1 = np.cos(q1), np.sin(q1)
    return np.stack([x, l1 * c1 - zp * s1, l1 * s1 + zp * c1], axis=1)


def jacobian(q: np.ndarray, l1: np.ndarray, lt: float = L_THIGH, lc: float = L_CALF,
             ) -> np.ndarray:
    """d(foot position)/dq, shape (n, 3, 3), trunk frame [m/rad]; see forward()."""
    q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2]
    q23 = q2 + q3
    s2, c2, s23, c23 = np.sin(q2), np.cos(q2), np.sin(q23), np.cos(q23)
    c1, s1 = np.cos(q1), np.sin(q1)
    zp = -lt * c2 - lc * c23
    dzp2 = lt * s2 + lc * s23
    dzp3 = lc * s23
    jac = np.zeros((q.shape[0], 3, 3))
    jac[:, 0, 1] = -lt * c2 - lc * c23
    jac[:, 0, 2] = -lc * c23
    jac[:, 1, 0] = -l1 * s1 - zp * c1
    jac[:, 1, 1] = -s1 * dzp2
    jac[:, 1, 2] = -s1 * dzp3
    jac[:, 2, 0] = l1 * c1 - zp * s1
    jac[:, 2, 1] = c1 * dzp2
    jac[:, 2, 2] = c1 * dzp3
    return jac


def inverse(p: np.ndarray, l1: np.ndarray, lt: float = L_THIGH, lc: float = L_CALF,
            ) -> np.ndarray:
    """Joint angles (n, 3) [rad] placing the foot centre at p (n, 3) [m, hip-relative, trunk frame].

    Knee-backward (calf angle < 0) branch; targets beyond 97 % of full reach are pulled in.
    """
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    d2 = np.maximum(py * py + pz * pz - l1 * l1, 1e-6)
    zp = -np.sqrt(d2)
    q1 = np.arctan2(pz, py) - np.arctan2(zp, l1)
    r = np.sqrt(px * px + d2)
    reach = 0.97 * (lt + lc)
    scale = np.minimum(1.0, reach / np.maximum(r, 1e-9))
    u, w = -px * scale, -zp * scale
    r2 = u * u + w * w
    cos3 = (r2 - lt**2 - lc**2) / (2.0 * lt * lc)
    q3 = -np.arccos(np.clip(cos3, -1.0, 1.0))
    q2 = np.arctan2(u, w) - np.arctan2(lc * np.sin(q3), lt + lc * np.cos(q3))
    q1 = (q1 + np.pi) % (2.0 * np.pi) - np.pi
    return np.stack([q1, q2, q3], axis=1)


def inverse_leg(px: float, py: float, pz: float, l1: float, lt: float = L_THIGH,
                lc: float = L_CALF) -> tuple[float, float, float]:
    """Scalar inverse() for one leg (fast path for the controller); same frames and units."""
    d2 = py * py + pz * pz - l1 * l1
    if d2 < 1e-6:
        d2 = 1e-6
    zp = -math.sqrt(d2)
    q1 = math.atan2(pz, py) - math.atan2(zp, l1)
    r = math.sqrt(px * px + d2)
    reach = 0.97 * (lt + lc)
    scale = reach / r if r > reach else 1.0
    u, w = -px * scale, -zp * scale
    cos3 = (u * u + w * w - lt * lt - lc * lc) / (2.0 * lt * lc)
    q3 = -math.acos(max(-1.0, min(1.0, cos3)))
    q2 = math.atan2(u, w) - math.atan2(lc * math.sin(q3), lt + lc * math.cos(q3))
    q1 = (q1 + math.pi) % (2.0 * math.pi) - math.pi
    return q1, q2, q3


def foot_force_torque(
    q1: float, q2: float, q3: float, l1: float, fx: float, fy: float, fz: float,
    lt: float = L_THIGH, lc: float = L_CALF,
) -> tuple[float, float, float]:
    """Joint torques [N m] J^T f for a force f [N] at the foot, trunk frame (one leg)."""
    s1, c1 = math.sin(q1), math.cos(q1)
    s2, c2 = math.sin(q2), math.cos(q2)
    s23, c23 = math.sin(q2 + q3), math.cos(q2 + q3)
    zp = -lt * c2 - lc * c23
    dzp2 = lt * s2 + lc * s23
    dzp3 = lc * s23
    t1 = fy * (-l1 * s1 - zp * c1) + fz * (l1 * c1 - zp * s1)
    t2 = fx * (-lt * c2 - lc * c23) + (fz * c1 - fy * s1) * dzp2
    t3 = fx * (-lc * c23) + (fz * c1 - fy * s1) * dzp3
    return t1, t2, t3
