"""The omniscient reference (``oracle``): an explorer that knows the true map. Eval only.

No deployable explorer can know the ground truth; this one does, to say how far the others
are from the best a planner on these worlds can do. ``trailblaze eval --explorer oracle``
binds it to each world (``bind_world``); anywhere else it refuses to act.

Plan (re-planned whenever the agent reaches its target, or the target has nothing left to
show):

1. visibility: for every free cell c, the set V(c) of cells a scan of the grid LiDAR from c
   marks free (the very scanner the grid world runs, on a blank map), computed once per
   world;
2. viewpoints by greedy set cover: from the cells a path reaches, repeatedly the one whose
   V shows the most cells not yet seen, until the cells seen reach the coverage goal (95 %
   of the free cells, then everything that can be seen);
3. their order by an open-path TSP from the agent's cell (``policy/explorers/tsp.py``,
   OR-Tools), path lengths by the planners' wavefront over the TRUE free cells;
4. the move: the feasible one (the safety filter's rules on the agent's own map) that most
   shortens the true path to the first viewpoint.

``lower_bound``: the analytic floor on the decisions to a coverage level: the cells still to
see over the most one move can show. A move from c to a neighbour c' shows at most
|V(c') minus V(c)| new cells (the agent scanned at c already), so no explorer needs fewer
than ceil((goal - |V(start)|) / max over moves of |V(c') minus V(c)|) decisions.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import sparse

from trailblaze.policy.explorers.base import AgentView, Explorer
from trailblaze.policy.explorers.classical import bfs_distance, descend
from trailblaze.policy.explorers.tsp import open_path
from trailblaze.policy.mapping.actions import ACTIONS, NULL_ACTION
from trailblaze.policy.mapping.grid import FREE, UNKNOWN, GridSpec
from trailblaze.policy.mapping.grid_lidar import GridLidar
from trailblaze.policy.mapping.grid_scan import GridScanner
from trailblaze.policy.mapping.occupancy import OccupancyMap

DEFAULT_TARGET = 0.95
"""The coverage level the first plans aim at (the headline metric's); then everything."""


class OracleNotBound(RuntimeError):
    """The oracle was asked to act without a ground-truth world (it is eval only)."""


def visibility(occupied: np.ndarray, grid: GridSpec, lidar_range: float,
               beams: int = 360) -> sparse.csr_matrix:
    """(cells, cells) bool CSR, row c: the cells a scan from cell c's centre marks free (all
    rows of occupied cells empty), by the grid world's own scanner on a blank map."""
    rows, cols = grid.shape
    scanner = GridScanner(GridLidar(lidar_range, beams))
    amap = OccupancyMap(grid, lidar_range + 1)
    indptr = [0]
    indices: list[np.ndarray] = []
    res = grid.resolution
    for flat in range(rows * cols):
        i, j = divmod(flat, cols)
        if not occupied[i, j]:
            amap._state.fill(UNKNOWN)
            amap._free.fill(False)
            amap._hit.fill(False)
            origin = np.array([grid.origin[0] + (j + 0.5) * res, grid.origin[1] + (i + 0.5) * res])
            scanner.scan_into(amap, occupied, grid, origin)
            seen = np.flatnonzero((amap.state == FREE).ravel() & ~occupied.ravel())
            indices.append(seen)
            indptr.append(indptr[-1] + len(seen))
        else:
            indptr.append(indptr[-1])
    idx = np.concatenate(indices) if indices else np.zeros(0, np.int64)
    data = np.ones(len(idx), dtype=np.int32)
    return sparse.csr_matrix((data, idx, np.asarray(indptr)), shape=(rows * cols, rows * cols))


def reachable(free: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """Bool: the free cells a path of moves (the safety filter's rules) reaches from start."""
    mask = np.zeros_like(free)
    mask[start] = True
    return bfs_distance(free, mask) >= 0


def lower_bound(vis: sparse.csr_matrix, free: np.ndarray, start: tuple[int, int],
                level: float) -> int:
    """Fewest decisions any explorer needs to see ``level`` of the free cells from ``start``
    (module docstring); a large number when the level cannot be reached at all."""
    rows, cols = free.shape
    reach = reachable(free, start)
    n_free = int(np.count_nonzero(free))
    goal = math.ceil(level * n_free - 1e-9)
    s = start[0] * cols + start[1]
    first = int(vis[s].sum())
    if first >= goal:
        return 0
    size = np.asarray(vis.sum(axis=1)).ravel()
    best = 0
    ii, jj = np.nonzero(reach)
    a = ii * cols + jj
    for di, dj in ACTIONS:
        if di == 0 and dj == 0:
            continue
        ti, tj = ii + di, jj + dj
        ok = (0 <= ti) & (ti < rows) & (0 <= tj) & (tj < cols)
        src, dst = a[ok], (ti * cols + tj)[ok]
        ok2 = reach.ravel()[dst]
        src, dst = src[ok2], dst[ok2]
        if len(src) == 0:
            continue
        both = np.asarray(vis[dst].multiply(vis[src]).sum(axis=1)).ravel()
        best = max(best, int((size[dst] - both).max()))
    seeable = int(np.count_nonzero(np.asarray(vis[np.flatnonzero(reach.ravel())].sum(axis=0))))
    if best == 0 or seeable < goal:
        return 10**9
    return math.ceil((goal - first) / best)


class OracleExplorer(Explorer):
    """Greedy set cover of the true LiDAR visibility, toured by an open-path TSP, re-planned
    as it goes (module docstring). Eval only: ``bind_world`` before the first ``act``."""

    name = "oracle"

    def __init__(self, target: float = DEFAULT_TARGET) -> None:
        if not 0 < target <= 1:
            raise ValueError(f"oracle target must be in (0, 1], got {target}")
        self.target = float(target)
        self._vis: sparse.csr_matrix | None = None

    def reset(self, rng: np.random.Generator) -> None:
        self._plan: list[tuple[int, int]] = []
        self._past_target = False
        self.plans = 0

    def bind_world(self, occupied: np.ndarray, grid: GridSpec, lidar_range: float,
                   beams: int = 360) -> None:
        """Give the oracle the true map of the episode about to run."""
        self._free = ~np.asarray(occupied, dtype=bool)
        self._vis = visibility(occupied, grid, lidar_range, beams)
        self._n_free = int(np.count_nonzero(self._free))
        self._goal = math.ceil(self.target * self._n_free - 1e-9)
        self._plan = []
        self._past_target = False
        self._dist_to: dict[tuple[int, int], np.ndarray] = {}

    def _true_dist(self, cell: tuple[int, int]) -> np.ndarray:
        d = self._dist_to.get(cell)
        if d is None:
            mask = np.zeros_like(self._free)
            mask[cell] = True
            d = self._dist_to[cell] = bfs_distance(self._free, mask)
        return d

    def _replan(self, view: AgentView) -> None:
        free = self._free
        rows, cols = free.shape
        seen = (view.map.state == FREE).ravel() & free.ravel()
        covered = int(np.count_nonzero(seen))
        goal = self._goal
        d_agent = self._true_dist(view.cell)
        cand = np.flatnonzero((d_agent >= 0).ravel())
        vis = self._vis[cand]
        unseen = ~seen
        if covered >= goal:
            goal = covered + int(np.count_nonzero(np.asarray(vis[:, unseen].sum(axis=0))))
        chosen: list[int] = []
        u = unseen.astype(np.int32)
        dflat = d_agent.ravel()[cand]
        while covered < goal:
            gains = vis @ u
            k = int(np.lexsort((dflat, -gains))[0])
            if gains[k] <= 0:
                break
            chosen.append(int(cand[k]))
            covered += int(gains[k])
            u[vis.indices[vis.indptr[k] : vis.indptr[k + 1]]] = 0
        self.plans += 1
        if not chosen:
            self._plan = []
            return
        cells = [divmod(c, cols) for c in chosen]
        n = len(cells)
        dist = np.zeros((n + 1, n + 1), dtype=np.int64)
        dist[0, 1:] = [d_agent[c] for c in cells]
        for a, ca in enumerate(cells):
            da = self._true_dist(ca)
            dist[a + 1, 1:] = [da[cb] for cb in cells]
        order = open_path(dist)
        self._plan = [cells[k - 1] for k in order]

    def _remaining(self, view: AgentView, cell: tuple[int, int]) -> int:
        cols = self._free.shape[1]
        vis, c = self._vis, cell[0] * cols + cell[1]
        row = vis.indices[vis.indptr[c] : vis.indptr[c + 1]]
        return int(np.count_nonzero(view.map.state.ravel()[row] != FREE))

    def act(self, view: AgentView) -> int:
        if self._vis is None:
            raise OracleNotBound("the oracle explorer needs the true map: it runs in "
                                 "`trailblaze eval` only")
        popped = False
        while self._plan and (self._plan[0] == view.cell
                              or self._remaining(view, self._plan[0]) == 0):
            self._plan.pop(0)
            popped = True
        reached = not self._past_target and self._covered(view) >= self._goal
        if reached:
            self._past_target = True
        if popped or reached or not self._plan:
            self._replan(view)
            if not self._plan:
                return NULL_ACTION
        target = self._plan[0]
        dist = self._true_dist(target)
        ctx = view.context
        a = descend(dist, view.cell, ctx.feasible)
        if a is None:  # the shortest true path needs a cell the agent has not seen: any closer
            best = None
            for m in np.flatnonzero(ctx.feasible):
                i, j = view.cell[0] + ACTIONS[m][0], view.cell[1] + ACTIONS[m][1]
                if m != NULL_ACTION and dist[i, j] >= 0 and (best is None or dist[i, j]
                                                             < best[0]):
                    best = (int(dist[i, j]), int(m))
            a = NULL_ACTION if best is None else best[1]
        return a

    def _covered(self, view: AgentView) -> int:
        return int(np.count_nonzero((view.map.state == FREE) & self._free))
