"""Scan-to-map matching: the LiDAR correction a real robot's mapper applies to its odometry.

A lab robot that maps with a 2-D LiDAR does not map on dead reckoning alone: a SLAM front
end (slam_toolbox, Cartographer, Hector) aligns each scan with the map built so far and
corrects the odometry by the offset it finds. Without it, a few tenths of a metre of drift
put a box face's returns into the free cell beside it (a phantom obstacle) or leave a cell
read free that is not (``false_free_cells``).

``ScanMatcher`` keeps the hits of every scan it has placed (thinned to one point per
``voxel_m`` square) and matches a new scan's hits to them by point-to-line ICP: each hit is
paired with its nearest kept point, the residual is measured along that point's surface
normal (from its neighbours), and damped Gauss-Newton steps solve for (dx, dy, dyaw). Of the
solution only the part along the directions the pairs constrain is used: a direction whose
information at the solution (eigenvalue of the normal matrix, in paired hits' worth, the yaw
as arc length at the hits' lever arm) is under ``min_information`` or
``min_information_share`` (5 %) of the largest keeps the odometry's value. A single flat
face pins only its normal and its turn; without that rule a scan of one face beside a few
points of a corner slid 0.09 m along the face (hardware_like seed 900's second scan). A
match is used only when enough of the scan's hits pair within ``inlier_m`` and the
correction stays inside ``max_correction_m`` / ``max_correction_rad``; otherwise the
odometry pose is kept (``Match.accepted`` False), as a front end that rejects a bad match
does. Hits are added to the kept points either way, so new ground joins the reference.

The correction is a rigid transform of the map frame, ``p' = R(dyaw) p + t``: applied to the
scan, to the estimate the walker steers by, and to the scans still in the sensing delay line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class Match:
    """One scan's match: the correction (dx, dy, dyaw), whether it was used, the share of
    hits paired within ``inlier_m`` and their RMS distance along the normals."""

    dx: float
    dy: float
    dyaw: float
    accepted: bool
    inliers: float
    rms_m: float
    reason: str = ""
    shift_m: float = 0.0
    """How far the correction moves the scan's origin (the robot), metres."""
    dims: int = 0
    """Directions of (x, y, yaw) the scene constrained (0-3); the others kept the odometry's
    value (a single flat face pins only its normal and its turn)."""


IDENTITY = Match(0.0, 0.0, 0.0, False, 0.0, 0.0, "no reference yet")


class ScanMatcher:
    """Point-to-line ICP of each scan's hits against the hits kept so far (module docstring)."""

    def __init__(self, *, voxel_m: float = 0.03, max_correction_m: float = 0.5,
                 max_correction_rad: float = 0.2, inlier_m: float = 0.08,
                 min_inliers: int = 40, min_inlier_share: float = 0.35,
                 min_information: float = 12.0, min_information_share: float = 0.05,
                 iterations: int = 25) -> None:
        self.voxel_m = float(voxel_m)
        self.max_correction_m = float(max_correction_m)
        self.max_correction_rad = float(max_correction_rad)
        self.inlier_m = float(inlier_m)
        self.min_inliers = int(min_inliers)
        self.min_inlier_share = float(min_inlier_share)
        self.min_information = float(min_information)
        self.min_information_share = float(min_information_share)
        self.iterations = int(iterations)
        self._cells: dict[tuple[int, int], tuple[float, float]] = {}
        self._tree: cKDTree | None = None
        self._pts = np.zeros((0, 2))
        self._normals = np.zeros((0, 2))

    @property
    def size(self) -> int:
        """Points kept (one per occupied voxel)."""
        return len(self._cells)

    def add(self, points: np.ndarray) -> None:
        """Keep ``points`` ((n, 2) map-frame hits): the first point of each voxel stays."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        pts = pts[np.isfinite(pts).all(axis=1)]
        if not len(pts):
            return
        keys = np.floor(pts / self.voxel_m).astype(np.int64)
        before = len(self._cells)
        for (i, j), p in zip(keys.tolist(), pts.tolist(), strict=True):
            self._cells.setdefault((i, j), (p[0], p[1]))
        if len(self._cells) != before:
            self._tree = None

    def _reference(self) -> cKDTree | None:
        if self._tree is None and len(self._cells) >= self.min_inliers:
            self._pts = np.array(list(self._cells.values()), dtype=float)
            self._tree = cKDTree(self._pts)
            k = min(7, len(self._pts))
            _, nb = self._tree.query(self._pts, k=k)
            nbr = self._pts[nb] - self._pts[nb].mean(axis=1, keepdims=True)
            cov = np.einsum("nki,nkj->nij", nbr, nbr)
            _, vec = np.linalg.eigh(cov)  # ascending: the smallest spread is the normal
            self._normals = vec[:, :, 0]
        return self._tree

    def match(self, points: np.ndarray, pivot: np.ndarray) -> Match:
        """The correction that aligns ``points`` ((n, 2) hits in the odometry's map frame) with
        the kept points; ``pivot`` (the scan origin) is the centre of the yaw correction."""
        tree = self._reference()
        src = np.asarray(points, dtype=float).reshape(-1, 2)
        src = src[np.isfinite(src).all(axis=1)]
        if tree is None:
            return IDENTITY
        if len(src) < self.min_inliers:
            return Match(0.0, 0.0, 0.0, False, 0.0, 0.0, "too few hits")
        c = np.asarray(pivot, dtype=float).reshape(2)
        rel = src - c
        th, t = 0.0, np.zeros(2)
        gate = max(2.0 * self.inlier_m, 0.3)
        for it in range(self.iterations):
            cur = _rotated(rel, th) + c + t
            d, idx = tree.query(cur, distance_upper_bound=gate)
            ok = np.isfinite(d)
            if np.count_nonzero(ok) < self.min_inliers:
                return Match(float(t[0]), float(t[1]), th, False,
                             float(np.count_nonzero(ok)) / len(src), float("nan"),
                             "too few pairs")
            q, n = self._pts[idx[ok]], self._normals[idx[ok]]
            p = cur[ok]
            r = np.einsum("ij,ij->i", p - q, n)  # signed distance along the normal
            w = 1.0 / (1.0 + (r / self.inlier_m) ** 2)  # Cauchy weights: outliers count less
            jac, arm = _jacobian(p - c - t, n)  # p - c - t: the rotated offsets from the pivot
            h = (jac * w[:, None]).T @ jac
            g = (jac * w[:, None]).T @ r
            lam = 1e-3 * max(float(np.trace(h)), 1e-9) + 1e-6
            step = -np.linalg.solve(h + lam * np.eye(3), g)
            t = t + step[:2]
            th += float(step[2]) / arm
            gate = max(self.inlier_m * 1.5, 0.85 * gate)
            if abs(step[2]) < 1e-5 and float(np.hypot(*step[:2])) < 1e-4 and it > 3:
                break
        # Keep only what the scene pins: the correction's part along the directions whose
        # information at the solution clears the bar (the rest stays the odometry's).
        h, arm = self._information(rel, c, t, th, tree)
        lam_h, vec = np.linalg.eigh(h)
        keep = lam_h >= max(self.min_information, self.min_information_share * float(lam_h[-1]))
        dims = int(np.count_nonzero(keep))
        if not dims:
            return Match(0.0, 0.0, 0.0, False, 0.0, float("nan"), "degenerate", 0.0, 0)
        v = vec[:, keep]
        z = v @ (v.T @ np.array([t[0], t[1], th * arm]))
        t, th = z[:2], float(z[2]) / arm
        cur = _rotated(rel, th) + c + t
        d, idx = tree.query(cur, distance_upper_bound=self.inlier_m)
        ok = np.isfinite(d)
        share = float(np.count_nonzero(ok)) / len(src)
        rms = (float(np.sqrt(np.mean(np.einsum("ij,ij->i", cur[ok] - self._pts[idx[ok]],
                                                 self._normals[idx[ok]]) ** 2)))
               if ok.any() else float("nan"))
        # As a rigid transform about the world origin: p' = R p + (c + t - R c).
        off = c + t - _rotated(c, th)
        dx, dy, shift = float(off[0]), float(off[1]), float(np.hypot(*t))
        if np.count_nonzero(ok) < self.min_inliers or share < self.min_inlier_share:
            return Match(dx, dy, th, False, share, rms, "too few inliers", shift, dims)
        if shift > self.max_correction_m or abs(th) > self.max_correction_rad:
            return Match(dx, dy, th, False, share, rms, "correction too large", shift, dims)
        return Match(dx, dy, th, True, share, rms, "", shift, dims)

    def _information(self, rel: np.ndarray, c: np.ndarray, t: np.ndarray, th: float,
                     tree: cKDTree) -> tuple[np.ndarray, float]:
        """The normal matrix of (dx, dy, arm x dyaw) at a solution (pairs within
        ``inlier_m``, weight 1 each) and the lever arm ``arm`` it scales the yaw by."""
        pr = _rotated(rel, th)
        d, idx = tree.query(pr + c + t, distance_upper_bound=self.inlier_m)
        ok = np.isfinite(d)
        jac, arm = _jacobian(pr[ok], self._normals[idx[ok]])
        return jac.T @ jac, arm


def _rotated(xy: np.ndarray, th: float) -> np.ndarray:
    """``xy`` ((..., 2)) turned by ``th`` about the origin."""
    cs, sn = math.cos(th), math.sin(th)
    return xy @ np.array([[cs, sn], [-sn, cs]])


def _jacobian(pr: np.ndarray, n: np.ndarray) -> tuple[np.ndarray, float]:
    """Each pair's residual along its normal ``n`` differentiated by (dx, dy, arm x dyaw), ``pr``
    the hits' rotated offsets from the pivot; ``arm`` their RMS lever arm (the yaw as arc
    length there, so that the three directions' information compares in one unit: paired
    hits' worth)."""
    arm = max(float(np.sqrt(np.mean(np.sum(pr * pr, axis=1)))) if len(pr) else 1.0, 0.1)
    jth = (-pr[:, 1] * n[:, 0] + pr[:, 0] * n[:, 1]) / arm
    return np.stack([n[:, 0], n[:, 1], jth], axis=1), arm


def apply(m: Match, xy: np.ndarray) -> np.ndarray:
    """``xy`` ((..., 2) map-frame points) moved by the correction ``m``."""
    cs, sn = math.cos(m.dyaw), math.sin(m.dyaw)
    p = np.asarray(xy, dtype=float)
    return np.stack([cs * p[..., 0] - sn * p[..., 1] + m.dx,
                     sn * p[..., 0] + cs * p[..., 1] + m.dy], axis=-1)
