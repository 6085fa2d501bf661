"""The contract of ``trailblaze bench --json``: a flat object of throughput figures
(docs/DESIGN.md, "Benchmarks"; the other file contracts are in ``trailblaze.contracts``)."""

from __future__ import annotations

from typing import TypedDict


class BenchFigures(TypedDict, total=False):
    """Every figure ``trailblaze bench`` emits; which appear depends on the parts run."""

    # part "grid" (trailblaze.policy.evaluation.benchmarks.run_all)
    grid_env_steps_per_s: float
    grid_env_steps_per_s_exploring: float
    grid_env_steps_per_s_random_moves: float
    frontier_cap: int
    frontier_cap_hit_rate: float
    frontiers_max: int
    decision_latency_ms: float
    decision_latency_ms_p95: float
    decision_latency_ms_sga_paper: float
    decision_latency_ms_sga_paper_p95: float
    decision_latency_ms_frontier: float
    decision_latency_ms_frontier_p95: float
    decision_latency_ms_utility: float
    decision_latency_ms_utility_p95: float
    decision_latency_ms_mmpf: float
    decision_latency_ms_mmpf_p95: float
    decision_latency_ms_tour: float
    decision_latency_ms_tour_p95: float
    decision_latency_ms_gnn_tour: float
    decision_latency_ms_gnn_tour_p95: float
    decision_latency_ms_oracle: float
    decision_latency_ms_oracle_p95: float
    # part "world" (trailblaze.sim.bench.world.world_benchmarks)
    arena_build_ms: float
    lidar_scan_ms: float
    lidar_scan_ms_multiray: float
    lidar_scan_ms_rangefinder: float
    physics_steps_per_s_nominal: float
    physics_steps_per_s_nominal_ring_parked: float
    physics_steps_per_s_nominal_ring_live: float
    # part "locomotion" (trailblaze.sim.bench.locomotion.locomotion_benchmarks)
    physics_steps_per_s: float
    real_time_factor_legged: float
    real_time_factor_planar: float
    real_time_factor_legged_cpu: float  # sim seconds per CPU second of the process
    real_time_factor_planar_cpu: float
    move_time_axial_s_median: float
    move_time_diagonal_s_median: float
    arrival_error_m_median: float
    arrival_error_m_max: float
    falls_in_40_moves: float
    timeouts_in_40_moves: float
    # part "runs" (trailblaze.sim.bench.runs.run_benchmarks): whole nominal runs, seed 4242
    real_time_factor_run_legged: float
    real_time_factor_run_legged_recorded: float
    real_time_factor_run_planar: float
    real_time_factor_run_planar_recorded: float
    real_time_factor_run_legged_cpu: float  # per CPU second of the process (all its threads)
    real_time_factor_run_legged_recorded_cpu: float
    real_time_factor_run_planar_cpu: float
    real_time_factor_run_planar_recorded_cpu: float
    # whole run over parts (with the locomotion part) and recorded over not (runs.run_ratios)
    run_over_bench_legged: float
    run_over_bench_planar: float
    recorded_over_unrecorded_legged: float
    recorded_over_unrecorded_planar: float
    run_over_bench_legged_cpu: float  # the same ratios of the per-CPU-second figures
    run_over_bench_planar_cpu: float
    recorded_over_unrecorded_legged_cpu: float
    recorded_over_unrecorded_planar_cpu: float
    # part "train", only with --only train (policy.evaluation.benchmarks.training_benchmarks)
    train_paper_steps_per_s: float
    train_paper_rollout_steps_per_s: float
    train_paper_update_ms_per_sample_epoch: float
    train_sga_steps_per_s: float
    train_sga_rollout_steps_per_s: float
    train_sga_update_ms_per_sample_epoch: float


BENCH_REQUIRED_KEYS: tuple[str, ...] = (
    "grid_env_steps_per_s", "grid_env_steps_per_s_exploring", "decision_latency_ms",
    "lidar_scan_ms", "physics_steps_per_s", "real_time_factor_legged",
    "real_time_factor_planar",
)
"""Always in ``trailblaze bench --json`` with the default parts (grid, world, locomotion)."""


# ---- the robustness study: ``trailblaze study robustness --out DIR`` -> ``DIR/study.json``
