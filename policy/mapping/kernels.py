"""Numba kernels of the grid world's exploring step (scan into map, window counts, potential).

Each kernel does, in one compiled loop, what a few dozen small numpy calls do in
``grid_scan.GridScanner.scan_into``, ``frontiers.WindowCounts.update`` and
``graph.paper.MapContext``; those numpy paths stay the reference (``ENABLED = False``) and
``tests/policy/mapping/test_kernels.py`` compares both on real episodes, bit for bit. Exact
by construction: integer sums in any order, the scan's float32 sums of distinct powers of
two (below 2^24) in any order, float64 arithmetic in numpy's order without fastmath.
"""

from __future__ import annotations

import numba
import numpy as np

ENABLED = True
"""Use the kernels; False runs the numpy reference paths (the tests compare the two)."""

_UNKNOWN, _FREE, _OCCUPIED = -1, 0, 1


@numba.njit(cache=True)
def scan_apply(near, table, n_beams, free_base, flat_off, base, free_flat, state_flat,
               hit_flat, t_enter, n_seg, cos, sin, ox, oy, res, pad, width, view,
               nudge):  # pragma: no cover - jitted
    """The fused scan's product and map writes (``GridScanner.scan_into``); returns n_d."""
    unknown_before = 0
    for a in range(view.shape[0]):
        for b in range(view.shape[1]):
            if view[a, b] == _UNKNOWN:
                unknown_before += 1
    n_col = table.shape[1]
    sums = np.zeros(n_col, np.float32)
    side = near.shape[1]
    for a in range(near.shape[0]):
        for b in range(side):
            if near[a, b]:
                row = a * side + b
                for c in range(n_col):
                    sums[c] += table[row, c]
    for w in range(n_col - n_beams):
        if free_base[w] and sums[n_beams + w] == 0:
            idx = base + flat_off[w]
            free_flat[idx] = True
            state_flat[idx] = _FREE
    for h in range(n_beams):
        s = sums[h]
        if s > 0:
            v = np.int64(s)
            nb = 0
            while v > 0:
                nb += 1
                v >>= 1
            rh = t_enter[h, n_seg - nb] + nudge
            hj = np.int64(np.floor((ox + rh * cos[h]) / res))
            hi = np.int64(np.floor((oy + rh * sin[h]) / res))
            idx = (hi + pad) * width + (hj + pad)
            hit_flat[idx] = True
            if not free_flat[idx]:
                state_flat[idx] = _OCCUPIED
    unknown_after = 0
    for a in range(view.shape[0]):
        for b in range(view.shape[1]):
            if view[a, b] == _UNKNOWN:
                unknown_after += 1
    return unknown_before - unknown_after


@numba.njit(cache=True)
def window_update(state, frontier, code, sums, box, k, p, frontier_known,
                  f_shift):  # pragma: no cover - jitted
    """``WindowCounts.update``: frontier refresh around ``box``, codes, window sums."""
    rows, cols = state.shape
    i0, i1, j0, j1 = box[0], box[1], box[2], box[3]
    if not frontier_known:
        i0, i1, j0, j1 = max(i0 - 1, 0), min(i1 + 1, rows), max(j0 - 1, 0), min(j1 + 1, cols)
        for i in range(i0, i1):
            for j in range(j0, j1):
                f = False
                if state[i, j] == _FREE:
                    for a in range(max(i - 1, 0), min(i + 2, rows)):
                        for b in range(max(j - 1, 0), min(j + 2, cols)):
                            if state[a, b] == _UNKNOWN:
                                f = True
                frontier[i, j] = f
    for i in range(i0, i1):
        for j in range(j0, j1):
            s = state[i, j]
            c = np.int32(1 << 6) if s == _UNKNOWN else (np.int32(1) if s == _FREE else 0)
            code[p + i, p + j] = c + (np.int32(frontier[i, j]) << f_shift)
    c0, c1 = max(i0 - k, -1), min(i1 + k, rows + 1)
    d0, d1 = max(j0 - k, -1), min(j1 + k, cols + 1)
    # Column sums over rows c-k..c+k, then row sums over columns d-k..d+k (integers: exact).
    n_j = d1 - d0 + 2 * k
    col = np.zeros((c1 - c0, n_j), np.int32)
    for c in range(c0, c1):
        for jj in range(n_j):
            t = np.int32(0)
            for a in range(c - k, c + k + 1):
                t += code[p + a, p + d0 - k + jj]
            col[c - c0, jj] = t
    for c in range(c0, c1):
        for d in range(d0, d1):
            t = np.int32(0)
            for b in range(2 * k + 1):
                t += col[c - c0, d - d0 + b]
            sums[c + 1, d + 1] = t


@numba.njit(cache=True)
def frontier_stats(frontier, sums, win, u_shift, f_shift):  # pragma: no cover - jitted
    """(cells (F, 2) row-major, counts (F, 4)) of the frontier mask:
    ``MapContext.frontier_cells`` and ``frontier_counts`` in one pass."""
    rows, cols = frontier.shape
    n = 0
    for i in range(rows):
        for j in range(cols):
            if frontier[i, j]:
                n += 1
    cells = np.empty((n, 2), np.int64)
    counts = np.empty((n, 4), np.int32)
    t = 0
    for i in range(rows):
        for j in range(cols):
            if frontier[i, j]:
                cells[t, 0] = i
                cells[t, 1] = j
                s = sums[i + 1, j + 1]
                fr = s & 63
                un = (s >> u_shift) & 63
                counts[t, 0] = fr
                counts[t, 1] = un
                counts[t, 2] = win - fr - un
                counts[t, 3] = s >> f_shift
                t += 1
    return cells, counts


@numba.njit(cache=True)
def potential(cells, counts, ci, cj):  # pragma: no cover - jitted
    """Phi of ``frontiers.potential`` from ``frontier_stats``' arrays (0 without frontiers)."""
    phi = 0.0
    for t in range(cells.shape[0]):
        d = np.hypot(np.float64(cells[t, 0] - ci), np.float64(cells[t, 1] - cj))
        v = counts[t, 1] / max(d, 1.0)
        if t == 0 or v > phi:
            phi = v
    return phi


@numba.njit(cache=True)
def route_clear(pts, corners, hx, hy):  # pragma: no cover - jitted
    """``clearance._route_clear``: no hit point strictly inside the footprint box swept along
    the legs between ``corners`` (k, 2), hits inside the box at ``corners[0]`` ignored. The
    same float operations as the numpy reference (a min or max, then one subtraction or
    addition per bound; strict comparisons), so the same answer."""
    c0x, c0y = corners[0, 0], corners[0, 1]
    lo0x, lo0y, hi0x, hi0y = c0x - hx, c0y - hy, c0x + hx, c0y + hy
    for n in range(pts.shape[0]):
        x, y = pts[n, 0], pts[n, 1]
        if lo0x < x < hi0x and lo0y < y < hi0y:
            continue  # inside the footprint where the robot stands: it may leave
        for k in range(corners.shape[0] - 1):
            px, py, qx, qy = corners[k, 0], corners[k, 1], corners[k + 1, 0], corners[k + 1, 1]
            if (min(px, qx) - hx < x < max(px, qx) + hx
                    and min(py, qy) - hy < y < max(py, qy) + hy):
                return False
    return True
