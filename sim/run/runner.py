"""The physics run loop: scan, map, explore, filter, walk; ends with a summary and a recording.

One decision (docs/DESIGN.md): LiDAR scan (MuJoCo rays) -> ``OccupancyMap.integrate`` ->
``explorer.act(AgentView)`` = a_pi -> safety filter = a_sigma -> the walker walks to the
centre of the cell ``cell + a_sigma``. A diagonal move goes through the centre of one of its
two orthogonal neighbours (the two-cell route of the paper's lab; the corner rule makes one of
them known free; the (i + di, j) one is taken when both are). A null move walks nowhere.

Bookkeeping readings fixed here:
* The agent's cell after a move is the waypoint cell when the walker arrived; after a walker
  timeout it is the cell the trunk actually ended in (clamped into the grid), so the map and
  the explorer keep describing where the robot really is.
* ``coverage_at_decision[k]`` is rho after decision k + 1's move and the scan taken there;
  ``coverage`` is the final rho (the initial scan counts; a run with zero decisions reports it).
* The run ends before a decision when rho >= target (``target_reached``), the decision or
  sim-time budget is used up (``budget_spent``) or SIGINT/SIGTERM arrived (``interrupted``: the
  current move is finished first); a fall or physics divergence ends it at once (``fell``); an
  unexpected exception gives ``error``. Summary and recording are written in every case.
* The robot starts at the start cell's centre heading +x (yaw 0) and keeps that heading (the
  walker walks sideways / diagonally).
"""

from __future__ import annotations

import hashlib
import json
import signal
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import yaml

from trailblaze.policy.explorers.base import AgentView
from trailblaze.policy.graph.paper import GraphBuilder
from trailblaze.policy.mapping.actions import ACTIONS, NULL_ACTION
from trailblaze.policy.mapping.clearance import route as move_route
from trailblaze.policy.mapping.frontiers import coverage, frontier_mask
from trailblaze.policy.mapping.occupancy import OccupancyMap
from trailblaze.policy.mapping.safety_filter import filter_action
from trailblaze.policy.mapping.worlds import WorldError, check_start, random_start
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.walker import Walker
from trailblaze.sim.run.provenance import checkpoint_identity, versions
from trailblaze.sim.run.recording import Recorder, RobotGeoms
from trailblaze.sim.run.scenario import Scenario
from trailblaze.sim.run.setup import input_error, load_explorer
from trailblaze.sim.world.arena import ArenaSpec, build_arena, build_world, wall_boxes
from trailblaze.sim.world.collisions import CollisionMonitor
from trailblaze.sim.world.lidar import MujocoLidar

STATUSES = ("target_reached", "budget_spent", "fell", "interrupted", "error")
EXIT_CODES = {"target_reached": 0, "budget_spent": 0, "fell": 1, "error": 1, "interrupted": 130}
"""Exit code per status (docs/DESIGN.md; interrupted uses the shell's 128 + SIGINT)."""
SETTLE_S = 0.4
"""Sim time the legged robot stands before the first scan, seconds."""
MAX_EVENTS = 200
"""Collision events listed in the summary (the count is never capped)."""
ROBOT_PREFIX = "go1/"
"""Name prefix of the robot's elements in the world model (an empty one makes MuJoCo warn)."""


@dataclass(frozen=True)
class Progress:
    """Live figures after each decision (for progress bars)."""

    decisions: int
    max_decisions: int
    coverage: float
    sim_time_s: float
    interventions: int
    collisions: int


@dataclass
class RunResult:
    """What a run produced: the summary dict, its status, exit code and output paths."""

    summary: dict[str, Any]
    rrd_path: Path | None
    error: str | None = None
    traceback: str | None = None

    @property
    def status(self) -> str:
        return str(self.summary["status"])

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self.status]


@dataclass
class _Stop:
    """Set by the signal handler; the loop polls it between decisions."""

    requested: bool = False
    signal_name: str = ""
    handlers: dict[int, Any] = field(default_factory=dict)


def _graph(explorer: Any, view: AgentView,
           builder: GraphBuilder) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(node cells, edge index, alpha or None) of the graph to draw for this decision.

    A GNN explorer's own graph comes from its last attention (last GATv2 layer, mean over
    heads, self-loops dropped, scaled so the largest alpha is 1). Its frontier nodes are the
    map's frontier cells in row-major order unless the explorer's frontier cap cut them; then
    only the waypoint edges are drawn. Other explorers get the paper's graph, unweighted.
    """
    ctx = view.context
    wp = np.asarray(view.cell)[None, :] + ACTIONS
    att = getattr(explorer, "last_attention", None)
    if att:
        ei, a = (np.asarray(v) for v in att[-1])
        a = a.mean(axis=1) if a.ndim == 2 else a.reshape(-1)
        loop = ei[0] == ei[1]
        ei, a = ei[:, ~loop], a[~loop]
        cap = getattr(getattr(explorer, "builder", None), "max_frontiers", builder.max_frontiers)
        if len(ctx.frontier_cells) <= cap:
            cells = np.concatenate([wp, ctx.frontier_cells])
        else:
            cells = wp
        ok = (ei < len(cells)).all(axis=0)
        ei, a = ei[:, ok], a[ok]
        top = float(a.max()) if a.size else 0.0
        return cells, ei, (a / top if top > 0 else a)
    obs = builder.build(ctx)
    keep = builder.select_frontiers(ctx)
    fr = keep[0] if isinstance(keep, tuple) else ctx.frontier_cells[keep]
    n = int(np.count_nonzero(obs["node_mask"]))
    cells = np.concatenate([wp, fr])[:n]
    return cells, obs["edge_index"][:, obs["edge_mask"] > 0], None


class _SignalGuard:
    """SIGINT / SIGTERM set a stop flag (a second one raises KeyboardInterrupt)."""

    def __init__(self, stop: _Stop) -> None:
        self.stop = stop
        self.active = threading.current_thread() is threading.main_thread()

    def __enter__(self) -> _SignalGuard:
        if self.active:
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.stop.handlers[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum: int, _frame: Any) -> None:
        if self.stop.requested:
            raise KeyboardInterrupt
        self.stop.requested = True
        self.stop.signal_name = signal.Signals(signum).name

    def __exit__(self, *exc: object) -> None:
        if self.active:
            for sig, h in self.stop.handlers.items():
                signal.signal(sig, h)


def run_scenario(
    scenario: Scenario,
    *,
    scenario_path: str | Path | None = None,
    rrd_path: str | Path | None = None,
    summary_path: str | Path | None = None,
    on_progress: Callable[[Progress], None] | None = None,
    handle_signals: bool = True,
) -> RunResult:
    """Run one scenario headless; returns the summary (docs/DESIGN.md keys and more).

    scenario_path: the YAML file (for its text, sha256 and relative checkpoint paths).
    rrd_path: recording file (None: no recording); summary_path: summary JSON file (None:
    not written). Both are written while SIGINT/SIGTERM are still held, so a signal cannot
    cut them short. Bad input raises InputError before anything is written; every other
    failure is reported as status "error" in the summary.
    """
    file = str(scenario_path) if scenario_path is not None else "<scenario>"
    base = Path(scenario_path).resolve().parent if scenario_path is not None else None
    raw = Path(scenario_path).read_bytes() if scenario_path is not None else b""
    text = raw.decode("utf-8", errors="replace")
    sha = hashlib.sha256(raw).hexdigest() if scenario_path is not None else ""
    # Arena rng, start rng, explorer rng: independent streams of the one seed.
    rng_arena, rng_start, rng_explorer = (
        np.random.default_rng(s) for s in np.random.SeedSequence(scenario.seed).spawn(3)
    )
    try:
        spec = scenario.arena
        arena = build_arena(spec, rng_arena)
        if scenario.start == "random":
            # A start where the body fits: otherwise it spawns touching an obstacle and its
            # LiDAR, or the body-aware filter, can leave it no way out.
            start = random_start(arena.world, rng_start, tuple(scenario.robot.footprint_m))
        else:
            start = (int(scenario.start[0]), int(scenario.start[1]))
            check_start(arena.world, start)
    except WorldError as err:
        raise input_error(err, file) from None
    explorer = load_explorer(scenario, file, base)
    explorer.reset(rng_explorer)

    t_wall0 = time.perf_counter()
    rec = Recorder(rrd_path) if rrd_path is not None else None
    stop = _Stop()
    state = _RunState(scenario, arena, start)
    error: str | None = None
    tb: str | None = None
    with _SignalGuard(stop) if handle_signals else _NullGuard():
        try:
            try:
                _loop(scenario, arena, spec, start, explorer, rec, text, state, stop, on_progress)
            except KeyboardInterrupt:
                state.status, state.reason = "interrupted", "second interrupt: move abandoned"
            except Exception as err:  # reported in the summary; the CLI shows it
                state.status, state.reason = "error", f"{type(err).__name__}: {err}"
                error, tb = state.reason, traceback.format_exc()
            if stop.requested and state.status not in ("fell", "error"):
                state.status = "interrupted"
                state.reason = f"{stop.signal_name or 'signal'} received"
            wall = time.perf_counter() - t_wall0
            summary = _summary(scenario, file, sha, explorer, base, state, wall)
            if summary_path is not None:
                out = Path(summary_path)
                out.parent.mkdir(parents=True, exist_ok=True)
                out.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
            if rec is not None:
                rec.log_summary(summary)
        finally:
            if rec is not None:
                rec.close()
    return RunResult(summary, Path(rrd_path) if rrd_path is not None else None, error, tb)


class _NullGuard:
    def __enter__(self) -> _NullGuard:
        return self

    def __exit__(self, *exc: object) -> None:
        return None


@dataclass
class _RunState:
    """Mutable figures of a run in progress."""

    scenario: Scenario
    arena: Any
    start: tuple[int, int]
    status: str = "budget_spent"
    reason: str = ""
    decisions: int = 0
    interventions: int = 0
    collisions: int = 0
    coverage: float = 0.0
    coverage_at_decision: list[float] = field(default_factory=list)
    distance_m: float = 0.0
    sim_time_s: float = 0.0
    cell: tuple[int, int] = (0, 0)
    timeouts: int = 0
    events: list[dict[str, Any]] = field(default_factory=list)


def _loop(
    s: Scenario,
    arena: Any,
    spec: ArenaSpec,
    start: tuple[int, int],
    explorer: Any,
    rec: Recorder | None,
    text: str,
    st: _RunState,
    stop: _Stop,
    on_progress: Callable[[Progress], None] | None,
) -> None:
    grid = arena.grid
    gt = arena.world.occupied
    lid = s.robot.lidar
    start_xy = grid.cell_center(*start)
    model, data, info = build_world(arena, s.locomotion, start_xy, 0.0, prefix=ROBOT_PREFIX)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, info.lidar_site)
    model.site_pos[site, 2] = lid.mount_height_m  # scan plane above the trunk origin
    mujoco.mj_forward(model, data)
    lidar = MujocoLidar(model, lid.beams, lid.range_m, site=info.lidar_site)
    monitor = CollisionMonitor(model, info.obstacles.keys())
    walker = Walker(model, data, s.locomotion, prefix=info.prefix)
    walker.reset_controller()
    geoms = RobotGeoms(model, C.ROBOT_GEOM_GROUP)
    amap = OccupancyMap(grid, max_range_hint=lid.range_m, clearance=tuple(s.robot.footprint_m))
    visits = np.zeros(grid.shape, dtype=np.int32)
    builder = GraphBuilder()
    period = 1.0 / s.recording.body_pose_rate_hz
    next_pose = [0.0]
    trunk = model.body(info.prefix + C.TRUNK_BODY).id

    if rec is not None:
        rec.set_time(0.0, 0)
        effective = yaml.safe_dump(effective_scenario(s), sort_keys=False)
        rec.log_text("scenario", (text.rstrip() + "\n\n" if text else "") +
                     "# ---- as run (after command-line / sweep overrides, defaults filled in)\n"
                     + "\n".join("# " + line if line else "#" for line in effective.splitlines()))
        circles, boxes = arena.world.circles, arena.world.boxes
        rec.log_arena(spec.size_m, circles, spec.obstacles.cylinders.height_m, boxes,
                      spec.obstacles.boxes.height_m, wall_boxes(spec))
        rec.log_map_legend()

    def on_step() -> None:
        new = monitor.update(data)
        st.collisions = monitor.count
        for e in new[: max(0, MAX_EVENTS - len(st.events))]:
            st.events.append({"time_s": e.time, "body": e.body, "obstacle": e.obstacle,
                              "position_m": [round(v, 4) for v in e.position]})
        if rec is None:
            return
        if new:
            rec.set_time(float(data.time), st.decisions)
            rec.log_metrics(collisions=st.collisions)
            rec.log_collisions(np.array([e.position for e in monitor.events]))
        if data.time + 1e-9 >= next_pose[0]:
            next_pose[0] = max(next_pose[0] + period, float(data.time))
            rec.set_time(float(data.time), st.decisions)
            rec.log_robot(data, geoms)
            rec.add_trail_point(data.xpos[trunk])

    def scan_and_log() -> None:
        mujoco.mj_kinematics(model, data)
        scan = lidar.scan(data)
        amap.integrate(scan)
        st.coverage = coverage(amap.state, gt)
        st.sim_time_s = float(data.time)
        if rec is not None:
            rec.set_time(st.sim_time_s, st.decisions)
            rec.log_scan(data.site_xpos[site], scan.points(), scan.hits)
            rec.log_map(grid, amap.state, frontier_mask(amap.state), st.cell)
            rec.log_metrics(coverage=st.coverage, interventions=st.interventions,
                            collisions=st.collisions, decisions=st.decisions)

    st.cell = start
    if s.locomotion == "legged":
        reason = walker.stand(SETTLE_S, on_step)
        if reason != "ok":
            st.status, st.reason = "fell", f"while standing: {reason}"
            return
    on_step()
    scan_and_log()
    path: list[tuple[int, int]] = [st.cell]
    lim = s.limits
    while True:
        if st.coverage >= lim.target_coverage:
            st.status, st.reason = "target_reached", f"coverage >= {lim.target_coverage}"
            return
        if st.decisions >= lim.max_decisions:
            st.status, st.reason = "budget_spent", f"{lim.max_decisions} decisions"
            return
        if st.sim_time_s >= lim.max_sim_time_s:
            st.status, st.reason = "budget_spent", f"{lim.max_sim_time_s} s sim time"
            return
        if stop.requested:
            return
        cell = st.cell
        visits[cell] += 1
        view = AgentView(amap, cell, visits, st.decisions)
        a_pi = int(explorer.act(view))
        # The filter's feasible set includes the body clearance of each move's path.
        a_sigma = filter_action(a_pi, view.context.feasible)
        intervened = a_sigma != a_pi
        if rec is not None:
            rec.set_time(float(data.time), st.decisions)
            cells, ei, alpha = _graph(explorer, view, builder)
            rec.log_graph(grid, cells, ei, alpha)
            rec.log_decision(grid, cell, a_pi, a_sigma, path,
                             getattr(explorer, "last_probs", None))
        st.decisions += 1
        st.interventions += int(intervened)
        if a_sigma != NULL_ACTION:
            cells = move_route(amap, cell, a_sigma)  # diagonals via a clear orthogonal cell
            target = cells[-1]
            route = [grid.cell_center(*c) for c in cells]
            res = walker.walk_to(route, lim.move_timeout_s, on_step)
            st.distance_m += res.distance_m
            if res.status == "fell":
                st.sim_time_s = float(data.time)
                st.status, st.reason = "fell", res.reason
                st.coverage_at_decision.append(st.coverage)
                return
            if res.status == "arrived":
                st.cell = target
            else:
                st.timeouts += 1
                i, j = grid.world_to_cell(np.array(res.xy))
                st.cell = (int(np.clip(i, 0, grid.rows - 1)), int(np.clip(j, 0, grid.cols - 1)))
        path.append(st.cell)
        scan_and_log()
        st.coverage_at_decision.append(st.coverage)
        if on_progress is not None:
            on_progress(Progress(st.decisions, lim.max_decisions, st.coverage, st.sim_time_s,
                                 st.interventions, st.collisions))


def _summary(s: Scenario, file: str, sha: str, explorer: Any, base: Path | None,
             st: _RunState, wall: float) -> dict[str, Any]:
    """The summary dict: docs/DESIGN.md's keys first, then the extras."""
    explorer_name = s.explorer.checkpoint or s.explorer.name
    return {
        "scenario": s.name,
        "scenario_sha256": sha,
        "seed": s.seed,
        "explorer": explorer_name,
        "locomotion": s.locomotion,
        "status": st.status,
        "coverage": st.coverage,
        "decisions": st.decisions,
        "interventions": st.interventions,
        "collisions": st.collisions,
        "coverage_at_decision": list(st.coverage_at_decision),
        "distance_m": st.distance_m,
        "sim_time_s": st.sim_time_s,
        "wall_time_s": wall,
        "real_time_factor": st.sim_time_s / wall if wall > 0 else 0.0,
        "reason": st.reason,
        "scenario_path": file,
        "greedy": s.explorer.greedy,
        "checkpoint": checkpoint_identity(s, explorer, base),
        "start_cell": list(st.start),
        "final_cell": list(st.cell),
        "move_timeouts": st.timeouts,
        "collision_events": list(st.events),
        "target_coverage": s.limits.target_coverage,
        "max_decisions": s.limits.max_decisions,
        "versions": versions(),
        # What actually ran (the file after command-line or sweep overrides); loads back with
        # trailblaze.sim.run.scenario.parse_scenario to re-run the exact configuration.
        "scenario_effective": effective_scenario(s),
    }


def effective_scenario(s: Scenario) -> dict[str, Any]:
    """The scenario that ran, as plain data (every field, defaults filled in)."""
    return s.model_dump(mode="json")
