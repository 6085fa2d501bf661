"""The planner on the robot: the explorer, the safety filter and the map update, without the
simulator (no MuJoCo, no Rerun), on the robot's own occupancy grid (docs/DEPLOY.md).

```python
from trailblaze.deploy import Planner
p = Planner("tour")              # a name, a checkpoint, an .onnx, module:attr, file.py:attr
p.reset(seed=0)
wp = p.plan(grid, resolution_m=0.05, origin_xy_m=(-3.0, -2.0), pose_xy_m=(1.0, 2.0))
wp.x_m, wp.y_m, wp.move, wp.filtered
```

``grid`` is a ROS ``nav_msgs/OccupancyGrid``-style int8 array: row r along +y from the
origin (the outer corner of cell (0, 0), the map's yaw 0), column c along +x, -1 unknown,
0..100 occupancy. It is resampled to the planner's cell size (``resample``) with stated
thresholds; the decision is then the harness's own (``policy.explorers.episode``,
``decision_context``): the same map type, the same body checks (the footprint swept along each
path, fed with obstacle points), the same escape from a trap, the same explorer and safety
filter, so a planner fed the maps of a simulated run makes the moves the run made
(``tests/test_deploy.py``). The planner keeps its own visit counts, step count and trail.

Dependencies: numpy, scipy and numba (the policy half's map kernels); onnxruntime for an
``.onnx`` policy; torch only for a ``.pt`` checkpoint or the names ``sga`` / ``sga-paper``.
This module imports none of the simulator's packages.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from trailblaze.policy.explorers.base import AgentView, Explorer
from trailblaze.policy.explorers.episode import decision_context, retrace
from trailblaze.policy.explorers.onnx import build_observation, onnx_inputs
from trailblaze.policy.graph.paper import MapContext
from trailblaze.policy.mapping.actions import ACTIONS, NULL_ACTION
from trailblaze.policy.mapping.clearance import add_obstacle_points, route
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN, GridSpec
from trailblaze.policy.mapping.occupancy import OccupancyMap
from trailblaze.policy.mapping.safety_filter import filter_action

__all__ = ["FREE_THRESHOLD", "MIN_FREE_SHARE", "OCCUPIED_THRESHOLD", "Planner", "Waypoint",
           "build_observation", "obstacle_points", "onnx_inputs", "resample", "to_occupancy_grid"]

OCCUPIED_THRESHOLD = 65
"""A ROS cell of value >= this (percent) is occupied (map_server's ``occupied_thresh`` 0.65)."""
FREE_THRESHOLD = 25
"""A ROS cell of value 0 <= v < this is free (map_server's ``free_thresh`` 0.25); values in
between, and -1, are unknown."""
MIN_FREE_SHARE = 0.5
"""A planner cell holding no occupied ROS cell is free when at least this share of its area
is covered by free ROS cells (ROS cells beyond the map's edge count as unknown)."""


@dataclass(frozen=True)
class Waypoint:
    """The planner's answer for one decision (map frame: the grid's frame, metres)."""

    x_m: float
    """x of the next waypoint: the centre of the target cell."""
    y_m: float
    """y of the next waypoint."""
    move: int
    """a_sigma, the move after the safety filter (``policy/mapping/actions.py``: 4 is the null
    move, stay)."""
    proposed: int
    """a_pi, the explorer's own move."""
    filtered: bool
    """The safety filter replaced the proposed move."""
    cell: tuple[int, int]
    """The target cell (row, column) in the planner's grid of this decision."""
    from_cell: tuple[int, int]
    """The robot's cell."""
    route_xy_m: tuple[tuple[float, float], ...]
    """The cell centres to walk through, in order, ending at the waypoint: a diagonal goes
    through the orthogonal neighbour whose path is clear; empty for the null move."""
    step: int
    """Decisions this planner took before this one."""
    frontiers: int
    """Frontier cells of the map as navigation sees it."""
    reason: str = ""
    """Why the move is the null move: ``boxed in`` (no feasible move), ``explorer chose to
    stay``, ``pose outside the map``; empty otherwise."""


def resample(grid: np.ndarray, resolution_m: float, origin_xy_m: tuple[float, float],
             cell_m: float, *, anchor_xy_m: tuple[float, float] | None = None,
             occupied_threshold: int = OCCUPIED_THRESHOLD, free_threshold: int = FREE_THRESHOLD,
             min_free_share: float = MIN_FREE_SHARE) -> tuple[np.ndarray, GridSpec]:
    """(state, spec): the ROS-style int8 ``grid`` as the planner's tri-state map (-1 unknown,
    0 free, 1 occupied) of ``cell_m`` cells, and its ``GridSpec``.

    The planner's cells lie on the lattice through ``anchor_xy_m`` (default: the grid's
    origin) and cover the whole grid. Each ROS cell belongs to the planner cell holding its
    centre. A planner cell is occupied when one of its ROS cells is >= ``occupied_threshold``;
    else free when its free ROS cells (0 <= v < ``free_threshold``) cover at least
    ``min_free_share`` of its area; else unknown. When the planner's cells are smaller than
    the ROS cells, each takes the class of the ROS cell under its centre. At equal, aligned
    cells the map is read cell for cell."""
    src = np.asarray(grid)
    if src.ndim != 2 or src.size == 0:
        raise ValueError(f"grid must be a non-empty 2-D array (rows along y), got shape "
                         f"{src.shape}")
    if not resolution_m > 0 or not cell_m > 0:
        raise ValueError(f"resolution_m and cell_m must be > 0 m, got {resolution_m}, {cell_m}")
    src = src.astype(np.int16)
    h, w = src.shape
    r, c = float(resolution_m), float(cell_m)
    ox, oy = (float(v) for v in origin_xy_m)
    ax, ay = (ox, oy) if anchor_xy_m is None else (float(v) for v in anchor_xy_m)
    eps = 1e-9 * max(c, 1.0)
    j0 = int(np.floor((ox - ax) / c + 1e-9))
    i0 = int(np.floor((oy - ay) / c + 1e-9))
    gx, gy = ax + j0 * c, ay + i0 * c
    cols = max(1, int(np.ceil((ox + w * r - gx) / c - 1e-9)))
    rows = max(1, int(np.ceil((oy + h * r - gy) / c - 1e-9)))
    spec = GridSpec(rows, cols, c, (gx, gy))
    occ = src >= occupied_threshold
    free = (src >= 0) & (src < free_threshold)
    state = np.full((rows, cols), UNKNOWN, dtype=np.int8)
    if c < r - eps:  # finer than the map: the ROS cell under each centre
        centres = spec.centers()
        sj = np.floor((centres[..., 0] - ox) / r).astype(np.int64)
        si = np.floor((centres[..., 1] - oy) / r).astype(np.int64)
        inside = (si >= 0) & (si < h) & (sj >= 0) & (sj < w)
        si, sj = np.clip(si, 0, h - 1), np.clip(sj, 0, w - 1)
        state[inside & free[si, sj]] = FREE
        state[inside & occ[si, sj]] = OCCUPIED
        return state, spec
    pj = np.floor((ox + (np.arange(w) + 0.5) * r - gx) / c).astype(np.int64)
    pi = np.floor((oy + (np.arange(h) + 0.5) * r - gy) / c).astype(np.int64)
    pj, pi = np.clip(pj, 0, cols - 1), np.clip(pi, 0, rows - 1)
    flat = (pi[:, None] * cols + pj[None, :]).ravel()
    n_occ = np.bincount(flat, weights=occ.ravel(), minlength=rows * cols).reshape(rows, cols)
    n_free = np.bincount(flat, weights=free.ravel(), minlength=rows * cols).reshape(rows, cols)
    per_cell = (c / r) ** 2  # ROS cells in a planner cell's area
    state[n_free >= min_free_share * per_cell - 1e-9] = FREE
    state[n_occ > 0] = OCCUPIED
    return state, spec


def obstacle_points(grid: np.ndarray, resolution_m: float, origin_xy_m: tuple[float, float],
                    occupied_threshold: int = OCCUPIED_THRESHOLD) -> np.ndarray:
    """(n, 2) map-frame points standing for the occupied ROS cells in the body checks: the
    centre, corners and edge midpoints of each occupied cell on an obstacle's outline (one
    with a non-occupied 4-neighbour, or on the map's edge: a swept box that reaches an
    obstacle's inside crosses its outline first), duplicates removed. What ``Planner.plan``
    uses when it is given no obstacle points."""
    occ = np.asarray(grid) >= occupied_threshold
    inner = np.zeros_like(occ)
    inner[1:-1, 1:-1] = (occ[1:-1, 1:-1] & occ[:-2, 1:-1] & occ[2:, 1:-1] & occ[1:-1, :-2]
                         & occ[1:-1, 2:])
    ii, jj = np.nonzero(occ & ~inner)
    if not len(ii):
        return np.zeros((0, 2))
    # On the half-cell lattice: integer keys, so shared corners and edges merge exactly.
    hi = (2 * ii[:, None] + np.repeat([0, 1, 2], 3)[None, :]).ravel()
    hj = (2 * jj[:, None] + np.tile([0, 1, 2], 3)[None, :]).ravel()
    key = np.unique(hi.astype(np.int64) * (2 * occ.shape[1] + 3) + hj)
    hi, hj = np.divmod(key, 2 * occ.shape[1] + 3)
    half = float(resolution_m) / 2
    return np.column_stack([origin_xy_m[0] + hj * half, origin_xy_m[1] + hi * half])


def to_occupancy_grid(state: np.ndarray) -> np.ndarray:
    """A tri-state map (-1 / 0 / 1, the harness's ``OccupancyMap.state``) as a ROS-style int8
    grid: -1 unknown, 0 free, 100 occupied (same rows and columns)."""
    s = np.asarray(state)
    out = np.full(s.shape, -1, dtype=np.int8)
    out[s == FREE] = 0
    out[s == OCCUPIED] = 100
    return out


def make_planner_explorer(spec: str | Explorer, greedy: bool = False) -> Explorer:
    """An explorer from any form the harness takes, through its registry
    (``policy.explorers.registry.make_explorer``): a name, a checkpoint ``*.pt``, an exported
    ``*.onnx``, a plugin ``package.module:attr`` or ``path/file.py:attr`` (a relative file from
    the current folder); an explorer object as it is."""
    if not isinstance(spec, str):
        if not (callable(getattr(spec, "act", None)) and callable(getattr(spec, "reset", None))):
            raise TypeError("explorer must be a name, a path, a plugin spec or an object with "
                            "reset(rng) and act(view)")
        return spec
    from trailblaze.policy.explorers.names import EXPLORER_NAMES
    from trailblaze.policy.explorers.plugin import FORMS, is_plugin_spec, resolve_spec
    from trailblaze.policy.explorers.registry import make_explorer

    if is_plugin_spec(spec):
        spec = resolve_spec(spec)
    elif spec not in EXPLORER_NAMES and not Path(spec).is_file():
        raise ValueError(f"unknown explorer {spec!r}: one of {', '.join(EXPLORER_NAMES)}, an "
                         f"existing checkpoint (*.pt) or exported policy (*.onnx), or a plugin "
                         f"{FORMS}")
    return make_explorer(spec, greedy=greedy)


class Planner:
    """The explorer behind the safety filter on a robot's occupancy grid; one decision per
    ``plan`` call (see the module docstring).

    explorer: any explorer form (``make_planner_explorer``); cell_m: the policy's cell size
    (the paper's and the shipped scenarios' 1 m); footprint_m: half extents (x, y) of the box
    the body needs clear, kept facing +x as in the harness ((0, 0): the grid-only filter);
    lidar_range_m: the sensor's range (the map's reach when it integrates scans); greedy:
    learned policies take their most likely move; the thresholds: ``resample``.
    """

    def __init__(self, explorer: str | Explorer = "tour", *, cell_m: float = 1.0,
                 footprint_m: tuple[float, float] = (0.45, 0.22), lidar_range_m: float = 5.0,
                 greedy: bool = False, occupied_threshold: int = OCCUPIED_THRESHOLD,
                 free_threshold: int = FREE_THRESHOLD,
                 min_free_share: float = MIN_FREE_SHARE) -> None:
        if not cell_m > 0:
            raise ValueError(f"cell_m must be > 0 m, got {cell_m}")
        hx, hy = (float(v) for v in footprint_m)
        if hx < 0 or hy < 0:
            raise ValueError(f"footprint_m must be >= 0 m, got {footprint_m}")
        if not 0 <= free_threshold <= occupied_threshold <= 101:
            raise ValueError("thresholds: 0 <= free_threshold <= occupied_threshold <= 101, got "
                             f"{free_threshold}, {occupied_threshold}")
        self.explorer = make_planner_explorer(explorer, greedy)
        self.name = getattr(self.explorer, "name", str(explorer))
        self.cell_m = float(cell_m)
        self.footprint_m = (hx, hy)
        self.lidar_range_m = float(lidar_range_m)
        self.thresholds = (int(occupied_threshold), int(free_threshold), float(min_free_share))
        self.map: OccupancyMap | None = None
        """The map of the latest decision (the harness's ``OccupancyMap``)."""
        self.context: MapContext | None = None
        """The latest decision's context (frontiers, feasible moves)."""
        self.cell: tuple[int, int] | None = None
        """The robot's cell at the latest decision, in ``self.map.grid``."""
        self.reset(0)

    @classmethod
    def from_scenario(cls, scenario: Any, explorer: str | Explorer | None = None,
                      **kwargs: Any) -> Planner:
        """A planner with the cell size, LiDAR range, footprint, explorer and greedy flag of a
        scenario: a validated ``Scenario``, a YAML path or a shipped scenario's name (loading
        a file validates it with the harness's scenario model, which needs the simulator's
        packages installed; a ``Scenario`` object needs nothing more). ``explorer`` and
        keywords override."""
        if isinstance(scenario, (str, Path)):
            from trailblaze.sim.scenario.loading import load_scenario, resolve_scenario

            scenario = load_scenario(resolve_scenario(scenario))
        s = scenario
        if explorer is None:
            explorer = s.explorer.checkpoint or s.explorer.name
        opts = {"cell_m": float(s.arena.cell_size_m),
                "footprint_m": tuple(float(v) for v in s.robot.footprint_m),
                "lidar_range_m": float(s.robot.lidar.range_m), "greedy": bool(s.explorer.greedy)}
        opts.update(kwargs)
        return cls(explorer, **opts)

    def reset(self, seed: int | None = 0, rng: np.random.Generator | None = None) -> None:
        """Start afresh: no visits, no trail, step 0; the explorer's generator is ``rng``, else
        ``numpy.random.default_rng(seed)`` (a harness run of seed s gives its explorer
        its stream ``explorer``,
        ``trailblaze.sim.episode.streams``)."""
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        self.explorer.reset(self.rng)
        self.step = 0
        """Decisions taken."""
        self.interventions = 0
        """Decisions where the safety filter replaced the proposed move."""
        self.visits: dict[tuple[int, int], int] = {}
        """Decisions taken at each cell, by lattice index (row, column from the anchor)."""
        self.trail: list[tuple[int, int]] = []
        """Lattice cells each leg walked started from (the harness's ``Episode.trail``)."""
        self._anchor: tuple[float, float] | None = None
        self._pending: tuple[list[tuple[int, int]], bool] | None = None
        self.map = self.context = self.cell = None

    # ------------------------------------------------------------------ one decision
    def build_map(self, grid: np.ndarray, resolution_m: float, origin_xy_m: tuple[float, float],
                  obstacles_xy_m: np.ndarray | None = None) -> OccupancyMap:
        """The planner's map of a ROS-style grid (``resample``), with the obstacle points of the
        body checks: ``obstacles_xy_m`` ((n, 2) map-frame points, e.g. the LiDAR hits the map
        was built from, as the harness uses them), else ``obstacle_points`` of the grid."""
        if self._anchor is None:
            self._anchor = (float(origin_xy_m[0]), float(origin_xy_m[1]))
        occ_t, free_t, share = self.thresholds
        state, spec = resample(grid, resolution_m, origin_xy_m, self.cell_m,
                               anchor_xy_m=self._anchor, occupied_threshold=occ_t,
                               free_threshold=free_t, min_free_share=share)
        amap = OccupancyMap(spec, max_range_hint=self.lidar_range_m, clearance=self.footprint_m)
        amap.state[...] = state
        amap._seen_free[...] = state == FREE
        amap._seen_hit[...] = state == OCCUPIED
        if amap.clearance > 0:
            pts = (obstacle_points(grid, resolution_m, origin_xy_m, occ_t)
                   if obstacles_xy_m is None else np.asarray(obstacles_xy_m, float).reshape(-1, 2))
            add_obstacle_points(amap, pts)
        amap.version += 1
        return amap

    def _offset(self, spec: GridSpec) -> tuple[int, int]:
        ax, ay = self._anchor
        return (int(round((spec.origin[1] - ay) / spec.resolution)),
                int(round((spec.origin[0] - ax) / spec.resolution)))

    def plan(self, grid: np.ndarray, resolution_m: float, origin_xy_m: tuple[float, float],
             pose_xy_m: tuple[float, float], obstacles_xy_m: np.ndarray | None = None
             ) -> Waypoint:
        """One decision: the next waypoint from the robot at ``pose_xy_m`` (map frame) on
        ``grid`` (ROS orientation, ``resolution_m`` metres per cell, ``origin_xy_m`` the outer
        corner of cell (0, 0)). Counts a visit of the robot's cell and a step. A robot with
        no feasible move, or outside the map, gets the null move (its own position), never an
        exception; a malformed grid raises ``ValueError``."""
        return self.decide(self.build_map(grid, resolution_m, origin_xy_m, obstacles_xy_m),
                           pose_xy_m)

    def decide(self, amap: OccupancyMap, pose_xy_m: tuple[float, float]) -> Waypoint:
        """One decision on a map of the harness's own type (``build_map``, or a map built
        from scans with ``OccupancyMap.integrate``, as ``trailblaze replay`` does); ``plan``
        calls it. The map's grid must lie on this planner's lattice (its first origin)."""
        if self._anchor is None:
            self._anchor = (float(amap.grid.origin[0]), float(amap.grid.origin[1]))
        spec = amap.grid
        oi, oj = self._offset(spec)
        i, j = (int(v) for v in spec.world_to_cell(np.asarray(pose_xy_m, dtype=float)))
        here = (i + oi, j + oj)
        if self._pending is not None:  # where the last move ended: the harness's trail rule
            legs, escaping = self._pending
            retrace(self.trail, here, legs, escaping)
            self._pending = None
        self.map, self.cell = amap, (i, j)
        step = self.step
        if not spec.contains(i, j):
            self.context = None
            self.step += 1
            x, y = (float(v) for v in pose_xy_m)
            return Waypoint(x, y, NULL_ACTION, NULL_ACTION, False, (i, j), (i, j), (), step, 0,
                            "pose outside the map")
        self.visits[here] = self.visits.get(here, 0) + 1
        visits = np.zeros(spec.shape, dtype=np.int32)
        for (vi, vj), n in self.visits.items():
            if 0 <= vi - oi < spec.rows and 0 <= vj - oj < spec.cols:
                visits[vi - oi, vj - oj] = n
        trail = [(ti - oi, tj - oj) for ti, tj in self.trail]
        ctx, escape = decision_context(amap, (i, j), trail)
        self.context = ctx
        view = AgentView(amap, (i, j), visits, step, ctx)
        a_pi = int(self.explorer.act(view))
        if not 0 <= a_pi < len(ACTIONS):
            raise ValueError(f"explorer {self.name!r} returned {a_pi}, not a move index 0..8")
        a_sigma = filter_action(a_pi, ctx.feasible)
        self.step += 1
        self.interventions += a_sigma != a_pi
        frontiers = int(np.count_nonzero(ctx.frontier))
        if a_sigma == NULL_ACTION:
            x, y = (float(v) for v in spec.cell_center(i, j))
            boxed = not ctx.feasible[np.arange(len(ACTIONS)) != NULL_ACTION].any()
            return Waypoint(x, y, NULL_ACTION, a_pi, a_sigma != a_pi, (i, j), (i, j), (), step,
                            frontiers, "boxed in" if boxed else "explorer chose to stay")
        cells = route(amap, (i, j), a_sigma) if amap.clearance > 0 else [
            (i + int(ACTIONS[a_sigma][0]), j + int(ACTIONS[a_sigma][1]))]
        if amap.clearance > 0:
            self._pending = ([(ci + oi, cj + oj) for ci, cj in [(i, j), *cells]],
                             a_sigma == escape)
        target = (i + int(ACTIONS[a_sigma][0]), j + int(ACTIONS[a_sigma][1]))
        pts = tuple(tuple(float(v) for v in spec.cell_center(*c)) for c in cells)
        x, y = pts[-1]
        return Waypoint(x, y, a_sigma, a_pi, a_sigma != a_pi, target, (i, j), pts, step,
                        frontiers)

    def observation(self, grid: np.ndarray, resolution_m: float,
                    origin_xy_m: tuple[float, float], pose_xy_m: tuple[float, float],
                    obstacles_xy_m: np.ndarray | None = None, observation: str | None = None
                    ) -> dict[str, np.ndarray]:
        """The ONNX inputs a graph policy would get at this decision (``build_observation`` on
        this planner's map, feasible moves and visit counts, the current visit included),
        without deciding: nothing is counted. ``observation``: the kind (default: the
        planner's graph explorer's own)."""
        builder = getattr(self.explorer, "builder", None)
        kind = observation or getattr(builder, "observation", None)
        if kind is None:
            raise ValueError(f"explorer {self.name!r} builds no graph; name an observation kind")
        amap = self.build_map(grid, resolution_m, origin_xy_m, obstacles_xy_m)
        spec = amap.grid
        oi, oj = self._offset(spec)
        i, j = (int(v) for v in spec.world_to_cell(np.asarray(pose_xy_m, dtype=float)))
        if not spec.contains(i, j):
            raise ValueError(f"pose {tuple(pose_xy_m)} lies outside the map")
        visits = np.zeros(spec.shape, dtype=np.int32)
        for (vi, vj), n in self.visits.items():
            if 0 <= vi - oi < spec.rows and 0 <= vj - oj < spec.cols:
                visits[vi - oi, vj - oj] = n
        visits[i, j] += 1
        ctx, _ = decision_context(amap, (i, j), [(a - oi, b - oj) for a, b in self.trail])
        mf = getattr(builder, "max_frontiers", 256)
        k = getattr(builder, "k", 3)
        return build_observation(ctx.state, (i, j), visits, observation=kind, max_frontiers=mf,
                                 k=k, feasible=ctx.feasible)
