"""Body clearance of a move: a real robot sweeps a corridor between cell centres, not a point.

The centre rasterization rule lets an obstacle reach almost to a free cell's centre, or sit
on the border between two free cells, so a move the grid calls safe can make a body of
real size touch an obstacle. With ``OccupancyMap(clearance=(hx, hy))`` the map keeps every
LiDAR hit point, and a move is clear only if the robot's footprint box (half extents hx, hy;
the walker keeps the body facing +x) swept along its path holds none of them (hits already
inside the footprint where the robot stands are ignored, so it can always leave). Paths are
the ones the robot walks: straight to an axial neighbour's centre; a diagonal via one of
its two orthogonal neighbours (as in the paper's lab: "the robot sequentially traverses two
adjacent cells"), whichever is clear, the (i + di, j) one first. A diagonal's second leg was
judged from the start cell, whose LiDAR cannot see the far side of an obstacle beside the
corner; ``leg_clear`` re-judges it from the corner cell after a fresh scan there.
A cell can turn out a trap once the robot stands in it: hits seen only from there block
every exit, and the cell it came from reads blocked (its footprint holds a hit the robot was
allowed to leave but may not re-enter). ``way_back`` then offers the move back along the
last leg walked (``trail``), a corridor the body has just swept.
"""

from __future__ import annotations

import numpy as np

from trailblaze.policy.mapping import kernels
from trailblaze.policy.mapping.actions import ACTIONS, N_ACTIONS, NULL_ACTION, action_index
from trailblaze.policy.mapping.grid import FREE
from trailblaze.policy.mapping.occupancy import OccupancyMap


def segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n,) distance from each of (n, 2) ``points`` to the segment from ``a`` to ``b``."""
    ab = b - a
    denom = float(ab @ ab)
    t = np.zeros(len(points)) if denom == 0 else np.clip((points - a) @ ab / denom, 0.0, 1.0)
    return np.hypot(*(points - (a + t[:, None] * ab)).T)


def candidate_routes(state: np.ndarray, cell: tuple[int, int], a: int) -> list[list[tuple]]:
    """The cell sequences (after ``cell``) the robot may walk for move ``a``."""
    di, dj = (int(v) for v in ACTIONS[a])
    i, j = cell
    target = (i + di, j + dj)
    if not (di and dj):
        return [[target]]
    rows, cols = state.shape
    out = []
    for mid in ((i + di, j), (i, j + dj)):
        if 0 <= mid[0] < rows and 0 <= mid[1] < cols and state[mid] == FREE:
            out.append([mid, target])
    return out


def _swept_box_holds(pts: np.ndarray, p: np.ndarray, q: np.ndarray, hx: float, hy: float):
    """Bool (n,): points strictly inside the footprint box swept from ``p`` to ``q`` (an
    axis-aligned path, so the swept region is itself a box)."""
    lo = np.minimum(p, q) - (hx, hy)
    hi = np.maximum(p, q) + (hx, hy)
    return np.all((pts > lo) & (pts < hi), axis=1)


def _route_clear(amap: OccupancyMap, pts: np.ndarray, cell: tuple, route: list[tuple]) -> bool:
    if len(pts) == 0:
        return True
    g = amap.grid
    hx, hy = amap.footprint
    cells = np.array([cell, *route])
    corners = g.cell_center(cells[:, 0], cells[:, 1])
    if kernels.ENABLED:
        return kernels.route_clear(np.ascontiguousarray(pts, dtype=np.float64), corners,
                                   float(hx), float(hy))
    # Hits already inside the footprint where the robot stands (seen only after it got
    # there) do not freeze it: any move may still leave.
    here = _swept_box_holds(pts, corners[0], corners[0], hx, hy)
    pts = pts[~here]
    return not any(
        _swept_box_holds(pts, p, q, hx, hy).any()
        for p, q in zip(corners[:-1], corners[1:], strict=True)
    )


def _nearby_hits(amap: OccupancyMap, cell: tuple[int, int]) -> np.ndarray:
    g = amap.grid
    c = g.cell_center(*cell)
    return amap.hits_near(c, 1.5 * g.resolution + amap.clearance)


def clear_moves(amap: OccupancyMap, cell: tuple[int, int]) -> np.ndarray:
    """Bool (9,): moves with at least one clear path (the null move always is)."""
    state = amap.nav_state()
    pts = _nearby_hits(amap, cell)
    ok = np.zeros(N_ACTIONS, dtype=bool)
    ok[NULL_ACTION] = True
    rows, cols = state.shape
    for a in range(N_ACTIONS):
        if a == NULL_ACTION:
            continue
        ti, tj = cell[0] + int(ACTIONS[a][0]), cell[1] + int(ACTIONS[a][1])
        if not (0 <= ti < rows and 0 <= tj < cols) or state[ti, tj] != FREE:
            continue
        ok[a] = any(_route_clear(amap, pts, cell, r) for r in candidate_routes(state, cell, a))
    return ok


def route(amap: OccupancyMap, cell: tuple[int, int], a: int) -> list[tuple[int, int]]:
    """The cells to walk through for move ``a``: the first clear candidate path (the first
    candidate if none is clear or the map keeps no clearance)."""
    state = amap.nav_state()
    routes = candidate_routes(state, cell, a) or [[(cell[0] + int(ACTIONS[a][0]),
                                                   cell[1] + int(ACTIONS[a][1]))]]
    if amap.clearance > 0:
        pts = _nearby_hits(amap, cell)
        for r in routes:
            if _route_clear(amap, pts, cell, r):
                return r
    return routes[0]


def leg_clear(amap: OccupancyMap, cell: tuple[int, int], nxt: tuple[int, int]) -> bool:
    """Whether the straight leg from ``cell`` to the neighbouring ``nxt`` is clear on the map
    as it is now: ``nxt`` free for navigation and the swept footprint holding no hit (hits
    inside the footprint at ``cell`` ignored, as in ``clear_moves``)."""
    state = amap.nav_state()
    rows, cols = state.shape
    if not (0 <= nxt[0] < rows and 0 <= nxt[1] < cols) or state[nxt] != FREE:
        return False
    if amap.clearance <= 0:
        return True
    return _route_clear(amap, _nearby_hits(amap, cell), cell, [nxt])


def way_back(amap: OccupancyMap, cell: tuple[int, int], trail: list[tuple[int, int]]
             ) -> int | None:
    """The escape move from a trap: the axial move back to ``trail[-1]``, the cell the last
    leg walked started from, when it is a mapped-free axial neighbour of ``cell``; else None.
    It skips the body checks: the robot has just walked that leg the other way and stood at
    both ends (its start cell may read blocked only because of a hit it was allowed to
    leave). Only for a cell with no other feasible move (``Episode`` asks)."""
    if not trail:
        return None
    back = trail[-1]
    di, dj = back[0] - cell[0], back[1] - cell[1]
    if abs(di) + abs(dj) != 1 or amap.state[back] != FREE:
        return None
    return action_index(di, dj)


def add_obstacle_points(amap: OccupancyMap, points_xy: np.ndarray) -> None:
    """Take (n, 2) world xy obstacle points as hit points of ``amap`` for the body checks
    (blocked cells and paths, ``hit_points``), as ``OccupancyMap.integrate`` does with a
    scan's hits, without changing ``state``: for a map whose cells come from elsewhere (a
    robot's occupancy grid, ``trailblaze.deploy``). Nothing to do without a clearance."""
    pts = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    if amap.clearance <= 0 or not len(pts):
        return
    g = amap.grid
    res = g.resolution
    margin = int(np.ceil(amap.clearance / res)) + 2  # farther out, a point blocks nothing
    if 2 * margin + 1 > amap.pad:
        amap._alloc(2 * margin + 1, amap.copy())
    px, py = pts[:, 0] - g.origin[0], pts[:, 1] - g.origin[1]
    keep = ((px >= -margin * res) & (px < (g.cols + margin) * res)
            & (py >= -margin * res) & (py < (g.rows + margin) * res))
    px, py = px[keep], py[keep]
    amap._inflate_hits(px, py, amap._state.shape[1])
    amap._block_edges(px, py)
    amap._hit_chunks.append(np.stack([px + g.origin[0], py + g.origin[1]], 1))
    amap.version += 1
    amap.dirty = (0, g.rows, 0, g.cols)
