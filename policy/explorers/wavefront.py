"""The planners' breadth-first wavefront (``classical.bfs_distance``) as one compiled loop.

``bfs_distance``'s numpy path shifts whole boolean masks once per move direction and level
(16 array operations per level, a level per move of the longest path): on the physics
harness's maps that was a third of a whole planar run's CPU time with ``utility`` as the
explorer (docs/BENCHMARKS.md). This queue-based kernel visits each cell once. Distances of
a breadth-first search do not depend on the order cells are visited in, and the kernel stops
where the numpy path stops (after the level that reaches ``stop_at``), so the two give the
same array; ``tests/policy/explorers/test_wavefront.py`` compares them on random maps with
and without body clearance.
"""

from __future__ import annotations

import numba
import numpy as np

ENABLED = True
"""Use the kernel; False runs ``bfs_distance``'s numpy reference path."""

_DI = np.array([1, -1, 0, 0, 1, 1, -1, -1], dtype=np.int64)
_DJ = np.array([0, 0, 1, -1, 1, -1, 1, -1], dtype=np.int64)


@numba.njit(cache=True, inline="always")
def _at(a, i, j):  # pragma: no cover - jitted
    """a[i, j], False outside the map (the numpy path's zero-filled shifts)."""
    return 0 <= i < a.shape[0] and 0 <= j < a.shape[1] and a[i, j]


@numba.njit(cache=True, inline="always")
def _axial_clear(east, north, i, j, di, dj):  # pragma: no cover - jitted
    """The body's path from (i, j) one cell along (di, 0) or (0, dj) is clear."""
    if dj == 1:
        return _at(east, i, j)
    if dj == -1:
        return _at(east, i, j - 1)
    if di == 1:
        return _at(north, i, j)
    return _at(north, i - 1, j)


@numba.njit(cache=True, inline="always")
def _allowed(free, east, north, has_edges, i, j, di, dj):  # pragma: no cover - jitted
    """The move (di, dj) from (i, j) under the safety filter's rules (``_move_masks``)."""
    if di == 0 or dj == 0:
        return (not has_edges) or _axial_clear(east, north, i, j, di, dj)
    if not has_edges:  # the corner rule: a free orthogonal neighbour
        return _at(free, i + di, j) or _at(free, i, j + dj)
    # Via (i + di, j), or via (i, j + dj): both legs clear, the corner cell free.
    if (_axial_clear(east, north, i, j, di, 0) and _at(free, i + di, j)
            and _axial_clear(east, north, i + di, j, 0, dj)):
        return True
    return (_axial_clear(east, north, i, j, 0, dj) and _at(free, i, j + dj)
            and _axial_clear(east, north, i, j + dj, di, 0))


@numba.njit(cache=True)
def wavefront(free, goal, stop_i, stop_j, has_edges, east, north):  # pragma: no cover - jitted
    """Moves from every free cell to the nearest goal cell, -1 where unreachable; with
    stop_i >= 0, stops before the level after the one that reaches (stop_i, stop_j).
    east / north: clear paths (``~edges``), read only with has_edges."""
    rows, cols = free.shape
    dist = np.full((rows, cols), -1, np.int32)
    qi = np.empty(rows * cols, np.int64)
    qj = np.empty(rows * cols, np.int64)
    n = 0
    for i in range(rows):
        for j in range(cols):
            if goal[i, j] and free[i, j]:
                dist[i, j] = 0
                qi[n] = i
                qj[n] = j
                n += 1
    head = 0
    d = 0
    while head < n:
        if stop_i >= 0 and dist[stop_i, stop_j] >= 0:
            break
        d += 1
        end = n
        while head < end:
            i = qi[head]
            j = qj[head]
            head += 1
            for k in range(8):
                di = _DI[k]
                dj = _DJ[k]
                ti = i + di
                tj = j + dj
                if not (0 <= ti < rows and 0 <= tj < cols) or dist[ti, tj] >= 0:
                    continue
                if free[ti, tj] and _allowed(free, east, north, has_edges, i, j, di, dj):
                    dist[ti, tj] = d
                    qi[n] = ti
                    qj[n] = tj
                    n += 1
    return dist
