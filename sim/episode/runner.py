"""The physics run: set up the world, then scan, map, explore, filter, walk; ends with a summary
and a recording.

One decision (docs/DESIGN.md) is ``policy.explorers.episode.Episode.step``, the same as in
the grid world: LiDAR scan (MuJoCo rays) -> ``OccupancyMap.integrate`` ->
``explorer.act(AgentView)`` = a_pi -> safety filter = a_sigma -> the walker walks to the
centre of the cell ``cell + a_sigma`` (``sim.episode.platform``: the robot as the episode's
platform). A null move walks nowhere.

Bookkeeping readings fixed here:
* ``coverage_at_decision[k]`` is rho after decision k + 1's move and the scan taken there;
  ``coverage`` is the final rho (the initial scan counts; a run with zero decisions reports it).
* The run ends before a decision when rho >= target (``target_reached``), the decision or
  sim-time budget is used up (``budget_spent``), the robot stopped making progress
  (``stuck``: ``limits.stuck_decisions`` decisions in a row changed neither the map nor its
  cell, or ``limits.stuck_map_decisions`` found nothing new wherever it walked, while
  frontiers remain) or SIGINT/SIGTERM arrived (``interrupted``: the
  current move is finished first); a fall or physics divergence ends it at once (``fell``); an
  unexpected exception gives ``error``. Summary and recording are written in every case.
* The robot starts at the start cell's centre heading +x (yaw 0) and keeps that heading (the
  walker walks sideways / diagonally).
"""

from __future__ import annotations

import json
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import yaml

from trailblaze.policy.explorers.episode import Episode, StepResult
from trailblaze.policy.mapping.dynamic import LiveMap
from trailblaze.policy.mapping.occupancy import OccupancyMap
from trailblaze.policy.mapping.worlds import WorldError, check_start, random_start
from trailblaze.sim.episode.build import input_error, load_explorer, robot_source
from trailblaze.sim.episode.ends import finished, pacing_window, reachable_frontiers
from trailblaze.sim.episode.interrupts import SignalGuard
from trailblaze.sim.episode.motion import MotionWatch
from trailblaze.sim.episode.platform import RobotPlatform
from trailblaze.sim.episode.status import EXIT_CODES, STATUSES
from trailblaze.sim.episode.streams import RunStreams
from trailblaze.sim.episode.summary import (
    MAX_EVENTS,
    Progress,
    RunResult,
    RunState,
    build_summary,
    effective_scenario,
)
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.stack import make_walker
from trailblaze.sim.realism.actuation import ActuationDelay
from trailblaze.sim.realism.estimator import PoseEstimator
from trailblaze.sim.realism.falls import FallWatch
from trailblaze.sim.realism.randomize import EncoderOffset, Pusher, apply_randomization
from trailblaze.sim.realism.sensor_noise import ControlRealism
from trailblaze.sim.recording.null import NullRecorder
from trailblaze.sim.recording.writer import Recorder, RobotGeoms
from trailblaze.sim.scenario.loading import Scenario
from trailblaze.sim.scenario.provenance import sha256_file
from trailblaze.sim.world.arena import FLOOR_GEOM_GROUP, MATERIAL_RGBA, ArenaSpec, build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.collisions import CollisionMonitor
from trailblaze.sim.world.dropoff import DropoffWatch, hole_cells, keepout_border
from trailblaze.sim.world.lidar import MujocoLidar
from trailblaze.sim.world.people import People
from trailblaze.sim.world.surfaces import SurfaceModel
from trailblaze.sim.world.terrain import GroundContactMonitor, SupportPlane, ground_below

__all__ = ["EXIT_CODES", "MAX_EVENTS", "STATUSES", "Progress", "RunResult", "effective_scenario",
           "finished", "pacing_window", "reachable_frontiers", "run_scenario"]

SETTLE_S = 0.4
"""Sim time the legged robot stands before the first scan, seconds."""
ROBOT_PREFIX = "go1/"
"""Name prefix of the robot's elements in the world model (an empty one makes MuJoCo warn)."""


def run_scenario(
    scenario: Scenario,
    *,
    scenario_path: str | Path | None = None,
    rrd_path: str | Path | None = None,
    summary_path: str | Path | None = None,
    on_progress: Callable[[Progress], None] | None = None,
    handle_signals: bool = True,
    live: str | None = None,
    recorder: Recorder | None = None,
) -> RunResult:
    """Run one scenario headless; returns the summary (docs/DESIGN.md keys and more).

    scenario_path: the YAML file (for its text, sha256 and relative checkpoint paths).
    rrd_path: recording file (None: no recording); summary_path: summary JSON file (None:
    not written); live: also stream the recording to this Rerun gRPC URL; recorder: one to
    use instead (``render`` draws frames in its own). Both files are written while
    SIGINT/SIGTERM are still held, so a signal cannot cut them short. Bad input raises
    InputError before anything is written; every other failure is reported as status "error"
    in the summary.
    """
    file = str(scenario_path) if scenario_path is not None else "<scenario>"
    base = Path(scenario_path).resolve().parent if scenario_path is not None else None
    raw = Path(scenario_path).read_bytes() if scenario_path is not None else b""
    text = raw.decode("utf-8", errors="replace")
    sha = sha256_file(Path(scenario_path)) if scenario_path is not None else ""
    arena, start, rng_explorer, rng_sensing = build_setting(scenario, file, sensing=True)
    spec = scenario.arena
    explorer = load_explorer(scenario, file, base)

    t_wall0 = time.perf_counter()
    rec = recorder or (Recorder(rrd_path, live=live) if rrd_path is not None else NullRecorder())
    stop = SignalGuard(active=handle_signals)
    state = RunState(scenario, arena, start)
    error: str | None = None
    tb: str | None = None
    with stop:
        try:
            try:
                explorer.reset(rng_explorer)  # a plugin's own code: its failure is an error
                robot = make_robot(state, explorer, rec, rng_sensing, file=file)
                log_setting(rec, state, spec, text)
                _explore(state, robot, explorer, stop, on_progress)
            except KeyboardInterrupt:
                state.end("interrupted", "second interrupt: move abandoned")
            except Exception as err:  # reported in the summary; the CLI shows it
                state.end("error", f"{type(err).__name__}: {err}")
                error, tb = state.reason, traceback.format_exc()
            if stop.requested:  # a fall or an error stands (RunState.end)
                state.end("interrupted", f"{stop.name or 'signal'} received")
            wall = time.perf_counter() - t_wall0
            summary = build_summary(scenario, file, sha, explorer, base, state, wall)
            if tb is not None:
                summary["traceback"] = tb
            if summary_path is not None:
                out = Path(summary_path)
                out.parent.mkdir(parents=True, exist_ok=True)
                out.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
            rec.log_summary(summary)
        finally:
            rec.close()
    return RunResult(summary, Path(rrd_path) if rrd_path is not None else None, error, tb)


def build_setting(scenario: Scenario, file: str = "<scenario>", sensing: bool = False,
                  ) -> Any:
    """(arena, start cell, the explorer's generator) of ``scenario.seed``, and with
    ``sensing`` the sensor-noise generator as a fourth item: the seed's streams ``arena``,
    ``start``, ``explorer``, ``sensing`` (``RunStreams``), so the same seed gives the same
    world and start in ``run_scenario`` and in the physics environments. A world that cannot
    be built is an InputError naming ``file`` and the field."""
    streams = RunStreams(scenario.seed)
    rng_start, rng_explorer = streams.get("start"), streams.get("explorer")
    try:
        base = Path(file).resolve().parent if file != "<scenario>" else None
        arena = build_arena(scenario.arena, streams.get("arena"),
                            ground_rng=streams.get("terrain"), base=base)
        if arena.start_cell is not None:  # the map's own start (arena.map.start_m)
            start = arena.start_cell
            check_start(arena.world, start)
        elif scenario.start == "random":
            # A start where the body fits: otherwise it spawns touching an obstacle and its
            # LiDAR, or the body-aware filter, can leave it no way out.
            start = random_start(arena.world, rng_start, tuple(scenario.robot.footprint_m))
        else:
            start = (int(scenario.start[0]), int(scenario.start[1]))
            check_start(arena.world, start)
    except WorldError as err:
        raise input_error(err, file) from None
    robot_source(scenario, file, check=True)  # a robot.model file that does not fit
    if sensing:
        return arena, start, rng_explorer, streams.get("sensing")
    return arena, start, rng_explorer


def make_robot(st: RunState, explorer: Any, rec: Recorder | None,
               rng_sensing: np.random.Generator | None = None, file: str = "<scenario>",
               ) -> RobotPlatform:
    """The world model with the robot at the start cell's centre, its LiDAR, collision
    monitor, walker and pose estimate: the episode's platform (``explorer``: whose graph the
    recording draws; None draws the paper's graph; ``rng_sensing``: the sensor noise's
    generator, default the seed's stream ``sensing``; ``rec`` None: a ``NullRecorder``;
    ``file``: the scenario file a relative robot.model path is read from)."""
    s, arena = st.scenario, st.arena
    rec = rec if rec is not None else NullRecorder()
    streams = RunStreams(s.seed)
    lid = s.robot.lidar
    start_xy = arena.grid.cell_center(*st.start)
    model, data, info = build_world(arena, s.locomotion, start_xy, 0.0, prefix=ROBOT_PREFIX,
                                    revision=s.robot.model_revision,
                                    source=robot_source(s, file))
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, info.lidar_site)
    if s.robot.lidar_mount is None:  # else the mount's offset placed it
        model.site_pos[site, 2] = lid.mount_height_m  # scan plane above the trunk origin
    mujoco.mj_forward(model, data)
    if rng_sensing is None:
        rng_sensing = streams.get("sensing")
    groups = (C.WORLD_GEOM_GROUP, FLOOR_GEOM_GROUP) if lid.tilt_with_body else (
        C.WORLD_GEOM_GROUP,)
    lidar = MujocoLidar(model, lid.beams, lid.range_m, site=info.lidar_site, geomgroups=groups,
                        floor_clearance=lid.floor_filter_m, noise_std_m=lid.noise_std_m,
                        dropout=lid.dropout, quantization_m=lid.quantization_m,
                        tilt_with_body=lid.tilt_with_body, rng=rng_sensing,
                        min_range_m=lid.min_range_m, scan_period_s=lid.scan_period_s,
                        dropout_run_beams=lid.dropout_run_beams,
                        dropout_rng=streams.get("lidar_dropout"))
    lidar.surfaces = SurfaceModel.of_arena(arena, model)  # dark surfaces (indoor)
    trunk = model.body(info.prefix + C.TRUNK_BODY).id
    monitor = CollisionMonitor(model, info.obstacles.keys(), trunk_body=trunk, cull_far=True)
    if s.robot.tracking is not None and s.locomotion == "planar":  # the robot's own tracking
        from trailblaze.sim.realism.tracking import TrackedWalker

        walker = TrackedWalker(model, data, s.robot.tracking, streams.get("tracking"),
                               info.prefix)
    else:
        walker = make_walker(model, data, s.locomotion, s.robot.controller, prefix=info.prefix,
                             robot=info.robot)
    st.walker = walker
    if s.arena.people.count:  # walking people, seen through the LiDAR only
        ppl = s.arena.people
        st.people = People(model, arena.world, ppl.count, ppl.speed_mps, ppl.pause_s,
                           streams.get("people"), tuple(start_xy))
        st.people.place(data)
    if len(arena.holes):  # drop-offs: counted, and in planar mode a fall
        st.dropoff = DropoffWatch(arena.holes, tuple(s.robot.footprint_m), data, model.body(
            info.prefix + C.TRUNK_BODY).id, s.locomotion == "planar")
        walker.fall_checks.append(st.dropoff.fall_reason)
    walker.physics_hooks.append(monitor)  # contacts at the physics rate near obstacles
    if lidar.rolling is not None:  # the beams cast over the scan period as the robot moves
        walker.physics_hooks.append(lidar.rolling)
    support = None
    if arena.ground is not None and s.locomotion == "legged":  # falls relative to the ground
        walker.ground_height = lambda p: ground_below(model, data, p)
        if lid.tilt_with_body:  # the floor filter measures from the ground under the feet
            support = SupportPlane(model, lambda: walker.gait.stance, info.prefix, info.robot)
            lidar.ground = support.height
    if arena.spec.terrain.bodies_touch_ground and s.locomotion == "legged":
        st.ground = GroundContactMonitor(model, info.prefix)
        walker.physics_hooks.append(st.ground)
        walker.fall_checks.append(st.ground.fall_reason)
    if s.randomize.active:  # after the walker: the controller keeps its nominal figures
        st.randomized = apply_randomization(s.randomize, model, streams.get("randomize"),
                                            info.prefix, site, streams.field)
        if s.randomize.push is not None and s.locomotion == "legged":
            st.pusher = Pusher(s.randomize.push, model, streams.get("push"), info.prefix)
            walker.physics_hooks.append(st.pusher)
        mujoco.mj_forward(model, data)
    if s.robot.control.active and s.locomotion == "legged":  # after randomize: its motors
        st.control = ControlRealism(s.robot.control, model, data, streams.get("control"),
                                    info.prefix, info.robot)
        walker.sensor_noise = st.control
        walker.physics_hooks.append(st.control)
    if "joint_offset_rad" in st.randomized and s.locomotion == "legged":  # unknown offsets
        walker.sensor_noise = EncoderOffset(model, info.prefix, st.randomized["joint_offset_rad"],
                                            walker.sensor_noise)
    latency = float(st.randomized.get("actuation_latency_s", s.robot.actuation.latency_s))
    if latency > 0 and s.locomotion == "legged":
        st.actuation = ActuationDelay(latency, model, data, info.prefix)
        walker.actuation = st.actuation
        walker.physics_hooks.append(st.actuation)
    drawn = s.randomize.actuation_latency_s  # the controller knows the nominal lag, not a draw
    walker.lag_s = (0.5 * (drawn[0] + drawn[1]) if drawn else s.robot.actuation.latency_s
                    ) if s.locomotion == "legged" else 0.0
    walker.reset_controller()
    st.motion = MotionWatch(model, walker, trunk, info.prefix, s.locomotion == "legged")
    if s.locomotion == "legged":  # what preceded a fall (summary "fall")
        st.fall_watch = FallWatch(model, info.prefix, walker.dt)
    loc = s.robot.localization
    estimator = None
    if loc.mode != "ground_truth" or s.robot.latency_s > 0:
        stance = (lambda: walker.gait.stance) if s.locomotion == "legged" else None
        estimator = PoseEstimator(loc, model, data, trunk, info.prefix, rng_sensing, stance,
                                  info.robot)
        estimator.encoder_offset = np.asarray(st.randomized.get("joint_offset_rad", 0.0))
        if loc.mode != "ground_truth":
            walker.pose_source = estimator.pose
    return RobotPlatform(arena=arena, model=model, data=data, site=site, lidar=lidar,
                         monitor=monitor, walker=walker,
                         geoms=RobotGeoms(model, C.ROBOT_GEOM_GROUP, trunk), trunk=trunk,
                         explorer=explorer, state=st, rec=rec, estimator=estimator,
                         latency_s=s.robot.latency_s, support=support)


def log_setting(rec: Recorder, st: RunState, spec: ArenaSpec, text: str) -> None:
    """The static part of the recording: the scenario (file and as run), arena, map legend."""
    if not rec.active:  # the scenario's text and the arena's shapes only for a recording
        return
    rec.set_time(0.0, 0)
    effective = yaml.safe_dump(effective_scenario(st.scenario), sort_keys=False)
    rec.log_text("scenario", (text.rstrip() + "\n\n" if text else "") +
                 "# ---- as run (after command-line / sweep overrides, defaults filled in)\n"
                 + "\n".join("# " + line if line else "#" for line in effective.splitlines()))
    a = st.arena
    rgba = (np.array([[255 * v for v in MATERIAL_RGBA[m]] for m in a.materials], dtype=np.uint8)
            if a.materials else None)
    rec.log_arena(a.spec.size_m, *a.placed(), ground=a.ground, box_rgba=rgba, tops=a.tops,
                  holes=a.holes)
    rec.log_map_legend()


def start_episode(st: RunState, robot: RobotPlatform) -> Episode | None:
    """Stand (legged), then the first scan: the episode, ready for its first decision (also
    ``st.episode``). None when the robot fell while standing (``st.status`` says so)."""
    s = st.scenario
    holes, marked = st.arena.holes, s.arena.indoor.dropoff.marked
    if s.mapping.clear_dynamic or (len(holes) and marked):
        amap = LiveMap(st.arena.grid, max_range_hint=s.robot.lidar.range_m,
                       clearance=tuple(s.robot.footprint_m), clear_dynamic=s.mapping.clear_dynamic)
        if len(holes) and marked:  # the deployment map's keepout layer
            amap.set_keepout(hole_cells(st.arena.grid, holes), keepout_border(holes))
    else:
        amap = OccupancyMap(st.arena.grid, max_range_hint=s.robot.lidar.range_m,
                            clearance=tuple(s.robot.footprint_m))
    ep = st.episode = Episode(robot)
    if s.locomotion == "legged":
        reason = robot.walker.stand(SETTLE_S, robot.on_step)
        if reason != "ok":
            st.end("fell", f"while standing: {reason}")
            robot.log_fall(f"fell while standing: {reason}", reason)
            return None
    robot.on_step()
    ep.reset(amap, st.start)
    robot.path.append(ep.cell)
    st.cells.append(ep.cell)
    return ep


def decide(st: RunState, robot: RobotPlatform, a_pi: int) -> StepResult:
    """One decision with the proposed move ``a_pi`` (filter, walk, scan: ``Episode.step``)
    and its bookkeeping: the path drawn in the recording and ``coverage_at_decision``. The
    step of ``run_scenario`` and of the physics environments."""
    ep = st.episode
    # The filter's feasible set includes the body clearance of each move's path.
    step = ep.step(a_pi)
    if not step.ended:  # a fall ends the move, and the episode, where it happened
        robot.path.append(ep.cell)
        st.cells.append(ep.cell)
    st.coverage_at_decision.append(st.coverage)
    return step


def _explore(st: RunState, robot: RobotPlatform, explorer: Any, stop: SignalGuard,
             on_progress: Callable[[Progress], None] | None) -> None:
    """Stand (legged), the first scan, then decisions until the run ends (``st.status``)."""
    ep = start_episode(st, robot)
    if ep is None:
        return
    while not finished(st) and not stop.requested:
        a_pi = int(explorer.act(ep.view()))
        if st.way_out_move is not None:  # the harness walks it out of a pocket (ends.way_out)
            a_pi = st.way_out_move
        if decide(st, robot, a_pi).ended:  # fell during the move
            return
        if on_progress is not None:
            on_progress(st.progress())
    if st.stuck_at is not None:  # on the timeline, where it was declared
        robot.log_event("stuck", f"stuck: {st.reason}",
                        position=(*st.stuck_at["position_m"], 0.0))
