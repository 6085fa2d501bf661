"""The MuJoCo robot as an episode's platform (``trailblaze.policy.explorers.episode``): it
scans with its rangefinder LiDAR, walks each move with its walker, watches for collisions
and logs everything to the recording.

A diagonal move goes through the centre of one of its two orthogonal neighbours (the two-cell
route of the paper's lab; ``policy.mapping.clearance.route``): the robot stops there, scans
into the map and walks the second leg only if it is still clear (``clearance.leg_clear``: the
start cell's LiDAR could not see behind an obstacle beside the corner); otherwise the move
ends in the corner cell. The agent's cell after a move
is the waypoint cell when the walker arrived; after a walker timeout it is the cell the trunk
actually ended in (clamped into the grid), so the map and the explorer keep describing where
the robot really is. A fall ends the episode during the move.

Sensing realism (``trailblaze.sim.realism.estimator``): every scan is moved into the frame of the
robot's pose estimate before it is mapped, the walker steers by that estimate, and with
``robot.latency_s`` > 0 a decision maps the scan and estimate from ``latency_s`` earlier
(kept every control step). With ``robot.localization.scan_matching`` each mapped scan is first
aligned with the scans before it (``trailblaze.sim.realism.scan_match``) and the estimate
corrected, as a LiDAR SLAM front end does. Each scan's estimate error (after any correction)
goes to ``RunState.pose_errors``; the corner look of a diagonal move uses the estimate too.
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import partial
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from trailblaze.policy.explorers.episode import Episode
from trailblaze.policy.graph.paper import GraphBuilder, MapContext
from trailblaze.policy.mapping.actions import ACTIONS
from trailblaze.policy.mapping.clearance import leg_clear
from trailblaze.policy.mapping.clearance import route as move_route
from trailblaze.policy.mapping.frontiers import coverage, frontier_mask
from trailblaze.sim.episode.summary import RunState
from trailblaze.sim.geometry import wrap_angle
from trailblaze.sim.realism import scan_match
from trailblaze.sim.realism.estimator import DelayLine, PoseEstimator, Sensed, reframe
from trailblaze.sim.realism.scan_match import ScanMatcher
from trailblaze.sim.recording.writer import Recorder, RobotGeoms
from trailblaze.sim.world.terrain import SupportPlane

if TYPE_CHECKING:  # the robot's parts, for the annotations only
    from trailblaze.policy.explorers.base import Explorer
    from trailblaze.sim.go1.walker import Walker
    from trailblaze.sim.world.arena import Arena
    from trailblaze.sim.world.collisions import CollisionMonitor
    from trailblaze.sim.world.lidar import MujocoLidar


class RobotPlatform:
    """Scan, move and per-control-step hooks of one physics run; figures go to ``state``."""

    def __init__(self, *, arena: Arena, model: mujoco.MjModel, data: mujoco.MjData, site: int,
                 lidar: MujocoLidar, monitor: CollisionMonitor, walker: Walker,
                 geoms: RobotGeoms, trunk: int, explorer: Explorer | None, state: RunState,
                 rec: Recorder,
                 estimator: PoseEstimator | None = None, latency_s: float = 0.0,
                 support: SupportPlane | None = None) -> None:
        self.grid = arena.grid
        self.gt = arena.world.occupied
        self.model, self.data, self.site, self.trunk = model, data, site, trunk
        self.lidar, self.monitor, self.walker, self.geoms = lidar, monitor, walker, geoms
        self.explorer, self.st, self.rec = explorer, state, rec
        s = state.scenario
        self.move_timeout_s = s.limits.move_timeout_s
        self.period = 1.0 / s.recording.body_pose_rate_hz
        self.next_pose = 0.0
        self.builder = GraphBuilder()
        self.estimator = estimator
        self.support = support
        """The feet's ground plane the LiDAR's floor filter measures from (uneven ground)."""
        self.delay = DelayLine(latency_s) if latency_s > 0 else None
        self.matcher = (ScanMatcher() if estimator is not None
                        and s.robot.localization.scan_matching else None)
        """The LiDAR's correction of the odometry (``robot.localization.scan_matching``)."""
        self._run_clearance: float | None = None
        """The run's smallest clearance before the current move (None outside moves)."""
        self.path: list[tuple[int, int]] = []
        """Cells the agent was in at each decision, then after each move (drawn each decision)."""

    # ------------------------------------------------------------------ every control step
    def on_step(self) -> None:
        """Collisions, and the body poses at the recording's rate."""
        st, data, rec = self.st, self.data, self.rec
        if st.people is not None and st.people.update(data):
            rec.set_time(float(data.time), st.decisions)
            rec.log_event("collision", "collision: the robot touched a person",
                          body="robot", obstacle="person",
                          position=tuple(float(v) for v in data.xpos[self.trunk]))
        if st.dropoff is not None and st.dropoff.update():
            rec.set_time(float(data.time), st.decisions)
            rec.log_event("dropoff", "drop-off: the footprint entered a hole in the floor",
                          position=tuple(float(v) for v in data.xpos[self.trunk]))
        if self.support is not None:
            self.support.update(data)
        if self.estimator is not None:
            self.estimator.update()
        if self.delay is not None:
            mujoco.mj_kinematics(self.model, data)
            self.delay.push(self.sense())
        new = self.monitor.update(data)
        st.collisions = self.monitor.count
        own, run = self.monitor.min_clearance, self._run_clearance
        st.min_clearance_m = run if own is None else own if run is None else min(own, run)
        st.add_events(new)
        if st.fall_watch is not None:
            st.fall_watch.update(data)
        if st.motion is not None:
            st.motion.update(data)
        if new:
            rec.set_time(float(data.time), st.decisions)
            rec.log_metrics(collisions=st.collisions)
            rec.log_collisions(np.array([e.position for e in self.monitor.events]))
            for e in new:  # at the physics step the contact began, not this control step
                rec.set_time(e.time, st.decisions)
                rec.log_event("collision", f"collision: {e.body} hit {e.obstacle}",
                              body=e.body, obstacle=e.obstacle, position=e.position)
        if data.time + 1e-9 >= self.next_pose:
            self.next_pose = max(self.next_pose + self.period, float(data.time))
            rec.set_time(float(data.time), st.decisions)
            rec.log_robot(data, self.geoms)
            if st.people is not None:
                ppl = st.scenario.arena.people
                rec.log_people(st.people.xy, ppl.radius_m, ppl.height_m)
            rec.add_trail_point(data.xpos[self.trunk], data.xquat[self.trunk])

    # ------------------------------------------------------------------ Platform hooks
    def scan(self, ep: Episode) -> int:
        """One LiDAR scan from the robot's pose into the map; coverage and the recording."""
        st, data, rec = self.st, self.data, self.rec
        mujoco.mj_kinematics(self.model, data)
        if self.estimator is None:
            scan = self.lidar.scan(data)
        else:
            used = self.sense()
            if self.delay is not None:
                self.delay.push(used)
                used = self.delay.at(float(data.time))
            used = self.matched(used)
            scan = used.scan
            st.pose_errors.append(math.hypot(used.est[0] - used.truth[0],
                                             used.est[1] - used.truth[1]))
            st.scan_ages_s.append(float(data.time) - used.time)
        roll = getattr(self.lidar, "rolling", None)
        if roll is not None:  # how skewed and how old the mapped scan's beams were
            stamp = float(data.time) if self.estimator is None else used.time
            if (skew := roll.skew_at(stamp)) is not None:
                st.scan_skews.append((skew[0], skew[1], float(data.time) - stamp + skew[2]))
        n_d = ep.map.integrate(scan)
        st.coverage = coverage(ep.map.state, self.gt)
        st.sim_time_s = float(data.time)
        if rec.active:  # the frontier mask only for the recording
            rec.set_time(st.sim_time_s, st.decisions)
            rec.log_scan(data.site_xpos[self.site], scan.points(), scan.hits)
            frontier = frontier_mask(ep.map.state)
            rec.log_map(self.grid, ep.map.state, frontier, ep.cell)
            rec.log_metrics(coverage=st.coverage, interventions=st.interventions,
                            collisions=st.collisions, decisions=st.decisions,
                            frontiers=int(np.count_nonzero(frontier)))
            if st.pose_errors:
                rec.log_metrics(pose_error_m=st.pose_errors[-1])
        return n_d

    def matched(self, used: Sensed) -> Sensed:
        """``used`` corrected by a scan match (``robot.localization.scan_matching``): the
        estimate, the delayed scans and this scan move by the offset found; its hits then join
        the matcher's reference. Unchanged without a matcher."""
        m = self.matcher
        if m is None:
            return used
        scan = used.scan
        hits = scan.points()[scan.hits]
        res = m.match(hits, scan.origin)
        self.st.scan_matches.append(res)
        if self.rec.active:  # each correction on the timeline (0 when refused)
            self.rec.set_time(float(self.data.time), self.st.decisions)
            self.rec.log_metrics(scan_match_correction_m=res.shift_m if res.accepted else 0.0)
        if res.accepted:
            assert self.estimator is not None
            self.estimator.correct(res.dx, res.dy, res.dyaw)
            fix = partial(_moved, res)
            if self.delay is not None:
                self.delay.moved(fix)
            used = fix(used)
            hits = scan_match.apply(res, hits)
        m.add(hits)
        return used

    def sense(self) -> Sensed:
        """A scan now, in the frame of the current pose estimate (kinematics must be current)."""
        assert self.estimator is not None
        truth, est = self.estimator.truth(), self.estimator.pose()
        return Sensed(float(self.data.time), reframe(self.lidar.scan(self.data), truth, est),
                      est, truth)

    def before_move(self, ep: Episode, a_pi: int, a_sigma: int) -> None:
        """The decision in the recording: its graph, a_pi, a_sigma, the path so far."""
        rec = self.rec
        if not rec.active:  # drawing the graph costs a graph build: only for a recording
            return
        rec.set_time(float(self.data.time), ep.steps)
        cells, ei, alpha = draw_graph(self.explorer, ep.context, ep.cell, self.builder)
        rec.log_graph(self.grid, cells, ei, alpha)
        rec.log_decision(self.grid, ep.cell, a_pi, a_sigma, self.path,
                         getattr(self.explorer, "last_probs", None))

    def move(self, ep: Episode, action: int) -> tuple[int, int] | None:
        """Walk the move's route; the cell the robot is in after it, None after a fall."""
        st, grid = self.st, self.grid
        cells = move_route(ep.map, ep.cell, action)  # diagonals via a clear orthogonal cell
        for k, c in enumerate(cells):
            # The move's own clearance (near misses), then the run's smallest again.
            self._run_clearance = st.min_clearance_m
            self.monitor.min_clearance = None
            target = grid.cell_center(*c)
            res = self.walker.walk_to([target], self.move_timeout_s, self.on_step)
            own = self.monitor.min_clearance
            self.monitor.min_clearance = st.min_clearance_m
            self._run_clearance = None
            if st.motion is not None and res.status != "fell":
                st.motion.move_ended(self.data, (float(target[0]), float(target[1])), own)
            st.distance_m += res.distance_m
            if res.status != "arrived" or k == len(cells) - 1:
                break
            mujoco.mj_kinematics(self.model, self.data)
            # Look again from the corner, with the pose the robot believes (not the truth).
            ep.map.integrate(self.lidar.scan(self.data) if self.estimator is None
                             else self.matched(self.sense()).scan)
            if not leg_clear(ep.map, c, cells[k + 1]):
                return c
        if res.status == "fell":
            st.sim_time_s = float(self.data.time)
            st.end("fell", res.reason)
            self.log_fall(f"fell: {res.reason}", res.reason)
            return None
        if res.status == "arrived":
            return cells[-1]
        st.timeouts += 1
        i, j = grid.world_to_cell(np.array(res.xy))
        end = (int(np.clip(i, 0, grid.rows - 1)), int(np.clip(j, 0, grid.cols - 1)))
        off = "" if end == tuple(cells[-1]) else f", not {tuple(cells[-1])}"
        self.log_event("timeout", f"move timeout: {res.reason}; ended in cell {end}{off}",
                       detail=res.reason)
        return end

    def log_fall(self, text: str, reason: str) -> None:
        """The fall explained (``falls.FallWatch``) into the summary, and its event at the
        fall's time naming the cause."""
        st = self.st
        if st.fall_watch is not None:
            st.fall = st.fall_watch.explain(float(self.data.time), reason, self.monitor.events,
                                            st.pusher)
            text += f"; cause: {st.fall['cause']} ({st.fall['detail']})"
        self.log_event("fall", text, detail=reason)

    def log_event(self, kind: str, text: str, **fields: object) -> None:
        """An event at the current sim time in the recording (``record_data``); at the trunk's
        position unless ``position`` is given."""
        fields.setdefault("position", tuple(float(v) for v in self.data.xpos[self.trunk]))
        self.rec.set_time(float(self.data.time), self.st.decisions)
        self.rec.log_event(kind, text, **fields)


def _moved(m: scan_match.Match, s: Sensed) -> Sensed:
    """A sensing in the frame corrected by ``m``: scan origin and headings, and the estimate."""
    o = scan_match.apply(m, np.asarray(s.scan.origin))
    e = scan_match.apply(m, np.asarray(s.est[:2]))
    return Sensed(s.time, replace(s.scan, origin=o, angles=np.asarray(s.scan.angles) + m.dyaw),
                  (float(e[0]), float(e[1]), wrap_angle(s.est[2] + m.dyaw)), s.truth)


def draw_graph(explorer: Explorer | None, ctx: MapContext, cell: tuple[int, int],
               builder: GraphBuilder) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(node cells, edge index, alpha or None) of the graph to draw for this decision.

    A GNN explorer's own graph comes from its last attention (last GATv2 layer, mean over
    heads, self-loops dropped, scaled so the largest alpha is 1). Its frontier nodes are the
    map's frontier cells in row-major order unless the explorer's frontier cap cut them; then
    only the waypoint edges are drawn. Other explorers get the paper's graph, unweighted.
    """
    wp = np.asarray(cell)[None, :] + ACTIONS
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
