"""Numba kernels of the collision monitor's clearance bounds (``collisions.CollisionMonitor``).

The monitor asks, once per control step, which (robot geom, obstacle) pairs could come
closer than the smallest clearance seen so far; in numpy that was a dozen small array calls
per step (``_lower_bounds`` and its masks). These loops compute the same lower bounds (exact
for upright cylinders and axis-aligned boxes, the bounding sphere otherwise) in one pass. They
only prune: the clearance itself is MuJoCo's ``mj_geomDistance`` on the pairs left, so the
result does not depend on the kernels (``tests/sim/world/test_collisions.py`` compares both
paths).
"""

from __future__ import annotations

import math

import numba
import numpy as np

ENABLED = True
"""Use the kernels; False runs the numpy reference (``CollisionMonitor._lower_bounds``)."""


@numba.njit(cache=True)
def _bound(px, py, k, obs_xy, obs_half, obs_radius, obs_is_box):  # pragma: no cover - jitted
    dx = px - obs_xy[k, 0]
    dy = py - obs_xy[k, 1]
    if obs_is_box[k]:
        bx = max(abs(dx) - obs_half[k, 0], 0.0)
        by = max(abs(dy) - obs_half[k, 1], 0.0)
        return math.hypot(bx, by)
    return math.hypot(dx, dy) - obs_radius[k]


@numba.njit(cache=True)
def trunk_bounds(px, py, which, obs_xy, obs_half, obs_radius, obs_is_box, reach
                 ):  # pragma: no cover - jitted
    """Lower bounds (trunk distance minus the robot's reach) to the obstacles ``which``."""
    out = np.empty(which.shape[0])
    for n in range(which.shape[0]):
        out[n] = _bound(px, py, which[n], obs_xy, obs_half, obs_radius, obs_is_box) - reach
    return out


@numba.njit(cache=True)
def candidate_pairs(px, py, local, geom_xy, geom_rbound, obs_xy, obs_half, obs_radius,
                    obs_is_box, reach, best):  # pragma: no cover - jitted
    """(i, k, bound) rows, likeliest first, of robot geom i and obstacle local[k] whose lower
    bound is below ``best``, among the local obstacles whose trunk bound is below it."""
    n_geom = geom_xy.shape[0]
    rows_i = np.empty(n_geom * local.shape[0], np.int64)
    rows_k = np.empty(n_geom * local.shape[0], np.int64)
    bounds = np.empty(n_geom * local.shape[0])
    m = 0
    for k in range(local.shape[0]):
        o = local[k]
        if _bound(px, py, o, obs_xy, obs_half, obs_radius, obs_is_box) - reach >= best:
            continue
        for i in range(n_geom):
            b = _bound(geom_xy[i, 0], geom_xy[i, 1], o, obs_xy, obs_half, obs_radius,
                       obs_is_box) - geom_rbound[i]
            if b < best:
                rows_i[m] = i
                rows_k[m] = k
                bounds[m] = b
                m += 1
    order = np.argsort(bounds[:m], kind="mergesort")
    return rows_i[:m][order], rows_k[:m][order], bounds[:m][order]
