"""The file contracts, defined once: run summary, eval ``metrics.json``, ``bench --json``, study.

``docs/DESIGN.md`` ("File contracts") describes every key named here; ``tests/test_contracts.py``
checks that real outputs of the runner, the evaluation and the benchmarks conform, and that
the doc names every key. Both halves may import this module: it imports only ``typing``.

A contract's required keys are always written; its optional keys are the extras the code
writes today (they may grow; a reader must ignore keys it does not know). ``problems(obj,
Contract)`` lists where a value breaks a contract (an empty list: it conforms).
"""

from __future__ import annotations

import types
import typing
from typing import Any, Literal, TypedDict, Union

Status = Literal["target_reached", "explored", "budget_spent", "fell", "stuck", "interrupted",
                 "error"]
"""How a physics run ended (``RunSummary.status``)."""
STATUSES: tuple[str, ...] = typing.get_args(Status)
EXIT_CODES: dict[str, int] = {"target_reached": 0, "explored": 0, "budget_spent": 0, "fell": 1,
                              "stuck": 1, "error": 1, "interrupted": 130}
"""Exit code of ``trailblaze run`` per status (2, bad input, has no status: nothing ran)."""
Locomotion = Literal["legged", "planar"]


# ---- the run summary: ``trailblaze run --summary P.json``, ``trailblaze inspect --json``


class CheckpointIdentity(TypedDict):
    path: str
    sha256: str
    """sha256 of the weights file, or ``"missing"``."""


class CollisionRecord(TypedDict):
    """One contact episode with one obstacle (a flickering touch is one event)."""

    time_s: float
    body: str
    obstacle: str
    position_m: list[float]
    duration_s: float
    peak_penetration_m: float
    bodies: list[str]


class StuckAt(TypedDict):
    """Where and when a run was declared ``stuck``."""

    cell: list[int]
    position_m: list[float]
    """The cell's centre, world x, y metres."""
    decision: int
    """The decisions taken when it was declared (the summary's ``decisions``)."""
    idle_decisions: int
    frontier_cells: int
    kind: Literal["still", "pacing", "circling", "wandering"]
    """With no scan finding anything new: ``still`` the robot stood in one cell, ``pacing``
    it went to and fro between two cells, ``circling`` it kept to a few cells (at most a
    third as many as decisions; ``limits.pacing_decisions``, or ``limits.stuck_decisions``
    for standing still), ``wandering`` it walked known cells for
    ``limits.stuck_map_decisions``."""
    cells: int
    """Distinct cells the robot was in over those idle decisions."""


class FallExplained(TypedDict):
    """What preceded a fall (``trailblaze.sim.realism.falls``)."""

    time_s: float
    cause: Literal["collision", "push", "unstable", "trip", "slip", "tilt", "unknown"]
    detail: str
    evidence: dict[str, Any]


class _RunSummaryRequired(TypedDict):
    scenario: str
    scenario_sha256: str
    seed: int
    explorer: str
    """Explorer name, or the checkpoint path the scenario named."""
    locomotion: Locomotion
    status: Status
    coverage: float
    decisions: int
    interventions: int
    collisions: int
    coverage_at_decision: list[float]
    distance_m: float
    sim_time_s: float
    wall_time_s: float
    real_time_factor: float


class PoseError(TypedDict):
    """Planar error of the pose estimate over a run's scans, metres."""

    median: float
    max: float


MedianMax = PoseError
"""The median and the largest of a run's samples."""


class LidarScan(TypedDict):
    """How the scans of a LiDAR that takes its time were mapped (``summary["lidar_scan"]``)."""

    scan_period_s: float
    skew_m: MedianMax
    skew_rad: MedianMax
    beam_age_s: MedianMax


class RunSummary(_RunSummaryRequired, total=False):
    """One physics run (``trailblaze.sim.episode.runner.run_scenario``)."""

    reason: str
    scenario_path: str
    greedy: bool
    checkpoint: CheckpointIdentity | None
    explorer_sha256: str | None
    """sha256 of the explorer's file: checkpoint / ``.onnx``, a plugin's ``.py`` or the module
    file a ``module:attr`` plugin resolves to; null for a built-in baseline (identified by
    ``versions.trailblaze``)."""
    end_reason: str
    """How the run ended, in words (the pattern of a ``stuck`` run, what an ``explored`` run
    left out of reach, the frontier cells a ``budget_spent`` run left)."""
    final_map: list[str] | None
    """The robot's own map at the end, one string per grid row (row 0 first): ``?`` unknown,
    ``.`` free, ``#`` occupied or too close for the body, ``F`` a frontier cell never scanned
    from, ``f`` one scanned from; null when the robot never scanned."""
    start_cell: list[int]
    final_cell: list[int]
    ground_contacts: int
    people_collisions: int
    """Contact episodes between the robot and the walking people (``arena.people``)."""
    dropoffs: int
    """Entries of the robot's footprint into a hole in the floor (``arena.indoor.dropoff``)."""
    terrain: str
    robot_model: str
    """``robot.model`` as given: ``go1`` or the quadruped MJCF file's path (docs/ROBOTS.md)."""
    randomized: dict[str, Any]
    control: dict[str, Any]
    move_timeouts: int
    escapes: int
    """Decisions that took the body-aware filter's escape move out of a trap cell
    (``policy.mapping.clearance.way_back``)."""
    collision_events: list[CollisionRecord]
    min_clearance_m: float | None
    """Smallest robot-obstacle distance along the run, metres (negative: a touch); None when
    nothing came within 2 m."""
    stuck_cell: list[int] | None
    """Where the run stopped making progress (status stuck, or nothing left to explore)."""
    stuck: StuckAt | None
    fall: FallExplained | None
    target_coverage: float
    max_decisions: int
    versions: dict[str, str]
    scenario_effective: dict[str, Any]
    traceback: str
    """Only with status ``error``: the Python traceback of the failure."""
    pose_error_m: PoseError
    """Error of the pose estimates the scans were mapped with (``robot.localization``)."""
    false_free_cells: int
    """Cells the final map calls free that are occupied in the ground truth."""
    false_occupied_cells: int
    """Cells the final map calls occupied that are free in the ground truth (phantom
    obstacles)."""
    # What the robot did with its commands (docs/DESIGN.md, ``trailblaze.sim.episode.motion``).
    tracking_error_mps: MedianMax | None
    arrival_error_m: MedianMax | None
    heading_error_rad: MedianMax | None
    foot_slip_m: float | None
    torque_saturation_share: float | None
    peak_torque_share: float | None
    near_misses: int
    scan_age_s: MedianMax | None
    lidar_scan: LidarScan | None
    """A rolling LiDAR's mapped scans (``robot.lidar.scan_period_s`` > 0); null otherwise."""
    pose_drift_m_per_m: float | None
    actuation: dict[str, Any]


class MarginFile(TypedDict, total=False):
    """``trailblaze margin --out DIR`` -> ``DIR/margin.json`` (docs/DESIGN.md)."""

    key: str
    lo: float
    hi: float
    passes_up_to: float | None
    fails_at: float | None
    levels: list[dict[str, Any]]


# ---- grid-world evaluation: ``trailblaze eval --out DIR`` -> ``DIR/metrics.json``

COVERAGE_LEVELS: tuple[str, ...] = ("0.8", "0.9", "0.95")
"""Keys of ``EvalMetrics.steps_to_coverage``."""
REPORT_STEPS: tuple[str, ...] = ("250", "500", "1000", "2500")
"""Keys of ``EvalMetrics.coverage_at_step``."""


class Quartiles(TypedDict):
    """Median and quartiles of a rate (linear interpolation, ``numpy.percentile``)."""

    median: float
    q1: float
    q3: float


class StepQuartiles(TypedDict):
    """Steps to a coverage level over all episodes, ``numpy.quantile(..., method="lower")``;
    null where the quantile falls among the episodes that never got there."""

    median: float | None
    q1: float | None
    q3: float | None
    never: int


class _EvalMetricsRequired(TypedDict):
    explorer: str
    episodes: int
    seed: int
    size: list[int]
    obstacles: int
    steps_to_coverage: dict[str, StepQuartiles]
    """Keyed by ``COVERAGE_LEVELS``."""
    coverage_at_step: dict[str, float | None]
    """Keyed by ``REPORT_STEPS``; null past the step budget."""
    intervention_rate: Quartiles


class EvalMetrics(_EvalMetricsRequired, total=False):
    """One explorer's evaluation (``trailblaze.policy.evaluation.evaluate.metrics``)."""

    steps: int
    final_coverage_median: float
    wall_s_per_episode: float
    config: dict[str, Any]


# ---- throughput: ``trailblaze bench --json`` (one flat object of numbers)


class SeedQuartiles(TypedDict):
    """Median and quartiles over a condition's seeds (``numpy.percentile(method="lower")``:
    each one a real run's figure); null when no run has the figure."""

    median: float | None
    q1: float | None
    q3: float | None


class StudyLevel(TypedDict):
    """One level of an axis: the condition it runs and its scenario overrides."""

    condition: str
    level: str
    overrides: dict[str, Any]


class StudyCell(TypedDict):
    """One condition x explorer over the seeds."""

    runs: int
    seeds: list[int]
    status: dict[str, int]
    falls: int
    collision_events: int
    coverage: SeedQuartiles
    decisions: SeedQuartiles
    collisions: SeedQuartiles
    pose_error_m: SeedQuartiles
    """Over each run's median pose error."""
    min_clearance_m: SeedQuartiles
    false_free_cells: SeedQuartiles
    interventions: SeedQuartiles


class StudyFile(TypedDict):
    """``trailblaze.sim.study.robustness.collect``."""

    study: str
    command: str
    scenario: str
    changes: dict[str, Any]
    seeds: list[int]
    explorers: list[str]
    dropout_per_noise_m: float
    axes: dict[str, list[StudyLevel]]
    conditions: dict[str, dict[str, StudyCell]]
    runs: int
    runs_with_results: int
    complete: bool
    wall_time_s: float
    reused: int
    machine: dict[str, Any]


# ---- checking a value against a contract


def problems(value: Any, tp: Any = RunSummary, path: str = "$") -> list[str]:
    """Where ``value`` breaks the type ``tp`` (a contract above or a plain annotation).

    Missing required keys and wrongly typed values are problems; extra keys are not. As in
    Python's typing an ``int`` passes for ``float``; a ``bool`` passes for neither.
    """
    if tp is Any:
        return []
    if typing.is_typeddict(tp):
        if not isinstance(value, dict):
            return [f"{path}: expected an object, got {type(value).__name__}"]
        hints = typing.get_type_hints(tp)
        out = [f"{path}.{k}: missing" for k in sorted(tp.__required_keys__) if k not in value]
        for k, sub in hints.items():
            if k in value:
                out += problems(value[k], sub, f"{path}.{k}")
        return out
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin is Literal:
        return [] if value in args else [f"{path}: {value!r} not one of {list(args)}"]
    if origin in (Union, types.UnionType):
        options = [problems(value, a, path) for a in args
                   if value is None or a is not type(None)]
        return [] if any(not p for p in options) else min(options, key=len)
    if origin is list:
        if not isinstance(value, list):
            return [f"{path}: expected a list, got {type(value).__name__}"]
        return [p for i, v in enumerate(value) for p in problems(v, args[0], f"{path}[{i}]")]
    if origin is dict:
        if not isinstance(value, dict):
            return [f"{path}: expected an object, got {type(value).__name__}"]
        return [p for k, v in value.items()
                for p in problems(k, args[0], f"{path} key") + problems(v, args[1],
                                                                       f"{path}.{k}")]
    if tp is type(None):
        return [] if value is None else [f"{path}: expected null, got {value!r}"]
    if tp is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif tp is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, tp)
    return [] if ok else [f"{path}: expected {tp.__name__}, got {type(value).__name__}"]


__all__ = [
    "COVERAGE_LEVELS", "EXIT_CODES", "REPORT_STEPS", "STATUSES",
    "CheckpointIdentity", "CollisionRecord", "EvalMetrics", "Locomotion",
    "Quartiles", "RunSummary", "SeedQuartiles", "Status", "StepQuartiles", "StudyCell",
    "StudyFile", "StudyLevel", "problems",
]
