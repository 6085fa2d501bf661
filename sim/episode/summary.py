"""A physics run's figures while it runs (``RunState``), after each decision (``Progress``)
and at its end: the summary dict (docs/DESIGN.md keys first, then extras) and ``RunResult``."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from trailblaze.contracts import RunSummary
from trailblaze.policy.explorers.episode import Episode
from trailblaze.policy.explorers.registry import LEARNED
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN
from trailblaze.sim.episode.build import explorer_file, resolve_checkpoint
from trailblaze.sim.episode.motion import empty_report
from trailblaze.sim.episode.status import EXIT_CODES, STATUSES
from trailblaze.sim.realism.actuation import PD_RATE_HZ
from trailblaze.sim.scenario.loading import Scenario
from trailblaze.sim.scenario.provenance import checkpoint_identity, versions

if TYPE_CHECKING:  # the parts a run is made of, for the annotations only
    from trailblaze.sim.episode.motion import MotionWatch
    from trailblaze.sim.go1.walker import Walker
    from trailblaze.sim.realism.actuation import ActuationDelay
    from trailblaze.sim.realism.falls import FallWatch
    from trailblaze.sim.realism.randomize import Pusher
    from trailblaze.sim.realism.sensor_noise import ControlRealism
    from trailblaze.sim.world.arena import Arena
    from trailblaze.sim.world.collisions import CollisionEvent
    from trailblaze.sim.world.dropoff import DropoffWatch
    from trailblaze.sim.world.people import People
    from trailblaze.sim.world.terrain import GroundContactMonitor

MAX_EVENTS = 200
"""Collision events listed in the summary (the count is never capped)."""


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

    summary: RunSummary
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
class RunState:
    """Mutable figures of a run in progress; decisions, interventions and the agent's cell are
    the episode's (zero and (0, 0) when the run failed before the robot was placed)."""

    scenario: Scenario
    arena: Arena
    start: tuple[int, int]
    status: str = "budget_spent"
    reason: str = ""
    collisions: int = 0
    coverage: float = 0.0
    coverage_at_decision: list[float] = field(default_factory=list)
    distance_m: float = 0.0
    sim_time_s: float = 0.0
    timeouts: int = 0
    _live: list[CollisionEvent] = field(default_factory=list)
    """The listed collision events (``collisions.CollisionEvent``s, still growing while open)."""
    min_clearance_m: float | None = None
    ground: GroundContactMonitor | None = None
    """The ``GroundContactMonitor`` (terrain with body-ground contact), else None."""
    randomized: dict[str, Any] = field(default_factory=dict)
    """The domain-randomization draws (``randomize.apply_randomization``)."""
    pusher: Pusher | None = None
    """The ``randomize.Pusher`` (randomize.push set, legged), else None."""
    control: ControlRealism | None = None
    """The ``control.ControlRealism`` (robot.control set, legged), else None."""
    people: People | None = None
    """The walking ``people.People`` (arena.people.count > 0), else None."""
    dropoff: DropoffWatch | None = None
    """The ``dropoff.DropoffWatch`` (an arena with drop-offs), else None."""
    actuation: ActuationDelay | None = None
    """The ``actuation.ActuationDelay`` (a delay set, legged), else None."""
    motion: MotionWatch | None = None
    """The ``motion.MotionWatch`` (tracking, arrival, slip, torque, near misses)."""
    way_out_move: int | None = None
    """The escape move out of a pocket the harness makes next (``ends.way_out``), else None:
    set before each decision."""
    stuck_cell: tuple[int, int] | None = None
    """Where the run stopped making progress (status stuck, or nothing left to explore)."""
    episode: Episode | None = None
    fall_watch: FallWatch | None = None
    """The ``falls.FallWatch`` (legged), else None."""
    fall: dict[str, Any] | None = None
    """What preceded the fall (``FallWatch.explain``), status fell only."""
    stuck_at: dict[str, Any] | None = None
    """Where and when the run was declared stuck: cell, world position, decision."""
    cells: list[tuple[int, int]] = field(default_factory=list)
    """The agent's cell after each decision, the start cell first (the pacing detector's)."""
    pose_errors: list[float] = field(default_factory=list)
    """Planar error of the pose estimate each scan was mapped with, metres."""
    scan_ages_s: list[float] = field(default_factory=list)
    scan_matches: list[Any] = field(default_factory=list)
    """Each scan match's result (``scan_match.Match``; robot.localization.scan_matching)."""
    """How old the sensing each scan's mapping used was, seconds (``robot.latency_s``)."""
    scan_skews: list[tuple[float, float, float]] = field(default_factory=list)
    """Per mapped scan of a rolling LiDAR (``robot.lidar.scan_period_s``): how far [m] and how
    much [rad] the LiDAR moved between its oldest beam and its reading, and the oldest
    beam's age at the decision [s]."""
    walker: Walker | None = None
    """The locomotion stack (``sim/go1/stack.py``) once the robot is placed."""

    def end(self, status: str, reason: str) -> None:
        """End the run as ``status`` (one of ``STATUSES``) because of ``reason``: the one place
        a run's status is set. An interrupt does not replace a fall or an error, which stand."""
        if status not in STATUSES:
            raise ValueError(f"status {status!r} is not one of {', '.join(STATUSES)}")
        if status == "interrupted" and self.status in ("fell", "error"):
            return
        self.status, self.reason = status, reason

    @property
    def decisions(self) -> int:
        return self.episode.steps if self.episode is not None else 0

    @property
    def interventions(self) -> int:
        return self.episode.interventions if self.episode is not None else 0

    @property
    def cell(self) -> tuple[int, int]:
        if self.episode is None:
            return (0, 0)
        return self.episode.cell if self.episode.cell is not None else self.start

    def add_events(self, events: list[CollisionEvent]) -> None:
        """List new collision events, up to ``MAX_EVENTS`` in all."""
        self._live.extend(events[: max(0, MAX_EVENTS - len(self._live))])

    def event_list(self) -> list[dict[str, Any]]:
        """The listed collision events as plain data; an episode still open when the run
        ended has the duration it had then."""
        return [{"time_s": e.time, "body": e.body, "obstacle": e.obstacle,
                 "position_m": [round(v, 4) for v in e.position],
                 "duration_s": round(e.duration_s, 6),
                 "peak_penetration_m": round(e.peak_penetration_m, 6),
                 "bodies": list(e.bodies)} for e in self._live]

    def progress(self) -> Progress:
        return Progress(self.decisions, self.scenario.limits.max_decisions, self.coverage,
                        self.sim_time_s, self.interventions, self.collisions)


def build_summary(s: Scenario, file: str, sha: str, explorer: Any, base: Path | None,
                  st: RunState, wall: float) -> RunSummary:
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
        "checkpoint": (ckpt := _checkpoint(s, explorer, base)),
        "explorer_sha256": _explorer_sha256(s, ckpt, base),
        "end_reason": end_reason(st),
        "start_cell": list(st.start),
        "final_cell": list(st.cell),
        "move_timeouts": st.timeouts,
        "escapes": st.episode.escapes if st.episode is not None else 0,
        "collision_events": st.event_list(),
        "stuck_cell": None if st.stuck_cell is None else list(st.stuck_cell),
        "stuck": st.stuck_at,
        "fall": st.fall,
        "min_clearance_m": (None if st.min_clearance_m is None
                            else round(st.min_clearance_m, 6)),
        "pose_error_m": _pose_error(st),
        "pose_drift_m_per_m": (round(st.pose_errors[-1] / st.distance_m, 6)
                               if st.pose_errors and st.distance_m > 0 else None),
        "scan_matching": _scan_matching(st),
        "false_free_cells": _false_free(st),
        "false_occupied_cells": _false_occupied(st),
        "final_map": final_map(st),
        "ground_contacts": 0 if st.ground is None else st.ground.count,
        "people_collisions": 0 if st.people is None else st.people.collisions,
        "dropoffs": 0 if st.dropoff is None else st.dropoff.count,
        "terrain": s.arena.terrain.kind,
        "controller": s.robot.controller if s.locomotion == "legged" else "planar",
        "robot_model": s.robot.model,
        "mpc": _mpc(st),
        "randomized": ({**st.randomized, "pushes": st.pusher.count} if st.pusher is not None
                       else dict(st.randomized)),
        "control": {} if st.control is None else st.control.report(),
        **(empty_report() if st.motion is None else st.motion.report()),
        "scan_age_s": _scan_age(st),
        "lidar_scan": _lidar_scan(st),
        "actuation": {"latency_s": None if st.actuation is None else st.actuation.latency_s,
                      "pd_rate_hz": PD_RATE_HZ},
        "target_coverage": s.limits.target_coverage,
        "max_decisions": s.limits.max_decisions,
        "versions": versions(),
        # What actually ran (the file after command-line or sweep overrides); loads back with
        # trailblaze.sim.scenario.loading.parse_scenario to re-run the exact configuration.
        "scenario_effective": effective_scenario(s),
    }


def _mpc(st: RunState) -> dict[str, float] | None:
    """The MPC stack's QP figures (solves, failures, mean solve time), else None."""
    w = st.walker
    if w is None or not hasattr(w, "solves"):
        return None
    return {"solves": int(w.solves), "failures": int(w.failures),
            "solve_ms_mean": round(w.cost_ms(), 4)}
def end_reason(st: RunState) -> str:
    """How the run ended, in words (the summary's ``end_reason``; ``reason`` is the short
    form)."""
    status, why, cov = st.status, st.reason, st.coverage
    if status == "target_reached":
        return (f"reached the target coverage {st.scenario.limits.target_coverage:g} "
                f"(coverage {cov:.3f}) in {st.decisions} decisions")
    if status in ("explored", "stuck"):
        return why
    if status == "budget_spent":
        left = ""
        if st.episode is not None and st.episode.map is not None:
            from trailblaze.sim.episode.ends import reachable_frontiers

            left = f", {reachable_frontiers(st.episode, count=True)} reachable frontier cells left"
        return f"spent its budget ({why}) at coverage {cov:.3f}{left}"
    if status == "fell":
        return f"fell after {st.decisions} decisions: {why}"
    if status == "error":
        return f"failed after {st.decisions} decisions: {why}"
    return f"interrupted after {st.decisions} decisions: {why}"


MAP_CHARS = {"unknown": "?", "free": ".", "occupied": "#", "frontier": "F",
             "frontier_scanned": "f"}
"""Characters of the summary's ``final_map``."""


def final_map(st: RunState) -> list[str] | None:
    """The robot's own map at the end, one string per grid row (row 0 first, the arena's
    y = 0 side), as navigation saw it: ``?`` unknown, ``.`` free, ``#`` occupied (or too
    close to an obstacle for the body), ``F`` a frontier cell it never scanned from, ``f``
    a frontier cell it did scan from. None when the robot never got to scan."""
    ep = st.episode
    if ep is None or ep.map is None or ep.context is None:
        return None
    nav, frontier = ep.context.state, ep.context.frontier
    chars = np.full(nav.shape, MAP_CHARS["free"], dtype="<U1")
    chars[nav == UNKNOWN] = MAP_CHARS["unknown"]
    chars[nav == OCCUPIED] = MAP_CHARS["occupied"]
    chars[frontier] = MAP_CHARS["frontier_scanned"]
    chars[frontier & (ep.visits == 0)] = MAP_CHARS["frontier"]
    return ["".join(row) for row in chars]


def _explorer_sha256(s: Scenario, ckpt: dict[str, str] | None, base: Path | None) -> str | None:
    """sha256 of the file the explorer came from: its checkpoint / .onnx, a plugin's file or
    the module file a ``module:attr`` plugin resolves to; None for a built-in baseline (the
    package version, ``versions.trailblaze``, identifies it)."""
    if ckpt is not None:
        return None if ckpt["sha256"] == "missing" else ckpt["sha256"]
    _, sha = explorer_file(s.explorer.name, None, base)
    return sha


def _pose_error(st: RunState) -> dict[str, float]:
    """{median, max} of the mapped pose estimates' planar error, metres (0 on ground truth)."""
    e = st.pose_errors or [0.0]
    return {"median": round(float(np.median(e)), 6), "max": round(float(np.max(e)), 6)}


def _scan_age(st: RunState) -> dict[str, float] | None:
    """{median, max} of how old the sensing each mapped scan used was, seconds (None: no
    pose estimate or delay kept them)."""
    if not st.scan_ages_s:
        return None
    e = st.scan_ages_s
    return {"median": round(float(np.median(e)), 6), "max": round(float(np.max(e)), 6)}


def _lidar_scan(st: RunState) -> dict[str, Any] | None:
    """A rolling LiDAR's scans as mapped: the scan period and {median, max} of their skew and
    of their oldest beam's age (None: every beam cast at once)."""
    if not st.scan_skews:
        return None
    cols = np.array(st.scan_skews)
    stat = {k: {"median": round(float(np.median(c)), 6), "max": round(float(np.max(c)), 6)}
            for k, c in zip(("skew_m", "skew_rad", "beam_age_s"), cols.T, strict=True)}
    return {"scan_period_s": st.scenario.robot.lidar.scan_period_s, **stat}


def _scan_matching(st: RunState) -> dict[str, Any] | None:
    """The LiDAR's corrections of the odometry (robot.localization.scan_matching; None when
    off): scans matched, how many corrections were used (``partial``: along fewer than all
    three of x, y, yaw, the scene pinning only those), {median, max} of their size and the
    reasons of the rejected ones."""
    if not st.scenario.robot.localization.scan_matching:
        return None
    ms = st.scan_matches
    used = [m for m in ms if m.accepted]
    why = Counter(m.reason for m in ms if not m.accepted)
    shift = [m.shift_m for m in used] or [0.0]
    turn = [abs(m.dyaw) for m in used] or [0.0]
    return {"scans": len(ms), "accepted": len(used),
            "partial": sum(1 for m in used if m.dims < 3),
            "correction_m": {"median": round(float(np.median(shift)), 6),
                             "max": round(float(np.max(shift)), 6)},
            "correction_rad": {"median": round(float(np.median(turn)), 6),
                               "max": round(float(np.max(turn)), 6)},
            "rejected": dict(sorted(why.items()))}


def _false_free(st: RunState) -> int:
    """Cells the final map calls free that are occupied in the ground truth."""
    if st.episode is None or st.episode.map is None:
        return 0
    return int(np.count_nonzero((st.episode.map.state == FREE) & st.arena.world.occupied))


def _false_occupied(st: RunState) -> int:
    """Cells the final map calls occupied that are free in the ground truth (phantom
    obstacles: a floor return taken for a hit, a return mapped from a wrong pose)."""
    if st.episode is None or st.episode.map is None:
        return 0
    return int(np.count_nonzero((st.episode.map.state == OCCUPIED) & ~st.arena.world.occupied))


def _checkpoint(s: Scenario, explorer: Any, base: Path | None) -> dict[str, str] | None:
    """{"path", "sha256"} of the GNN checkpoint the explorer loaded; None for baselines."""
    if s.explorer.name not in LEARNED:
        return None
    path = getattr(explorer, "checkpoint_path", None)
    return checkpoint_identity(path if path is not None else resolve_checkpoint(s, base))


def effective_scenario(s: Scenario) -> dict[str, Any]:
    """The scenario that ran, as plain data (every field, defaults filled in)."""
    return s.model_dump(mode="json")
