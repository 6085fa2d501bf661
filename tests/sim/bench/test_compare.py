"""``trailblaze bench --compare`` and the whole-run figures: real files, real runs."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest

from trailblaze.sim.bench.runs import run_ratios, whole_run
from trailblaze.sim.cli import main
from trailblaze.sim.cli.bench import comparison, direction


def test_each_figure_knows_which_way_is_faster() -> None:
    assert direction("grid_env_steps_per_s_exploring") == 1
    assert direction("real_time_factor_run_planar_recorded") == 1
    assert direction("run_over_bench_legged") == 1
    assert direction("decision_latency_ms_sga_paper") == -1
    assert direction("train_paper_update_ms_per_sample_epoch") == -1
    assert direction("arrival_error_m_max") == 0
    assert direction("falls_in_40_moves") == 0


def test_comparison_gives_speedups_above_one_for_faster_either_way() -> None:
    base = {"grid_env_steps_per_s": 100.0, "lidar_scan_ms": 0.2, "frontiers_max": 10.0,
            "only_then": 1.0}
    now = {"grid_env_steps_per_s": 150.0, "lidar_scan_ms": 0.1, "frontiers_max": 12.0,
           "only_now": 1.0}
    rows = {r["figure"]: r for r in comparison(now, base)}
    assert set(rows) == {"grid_env_steps_per_s", "lidar_scan_ms", "frontiers_max"}
    assert rows["grid_env_steps_per_s"]["speedup"] == pytest.approx(1.5)
    assert rows["lidar_scan_ms"]["ratio"] == pytest.approx(0.5)
    assert rows["lidar_scan_ms"]["speedup"] == pytest.approx(2.0)
    assert rows["frontiers_max"]["speedup"] is None


def test_ratios_of_whole_runs_to_parts() -> None:
    r = run_ratios({"real_time_factor_legged": 100.0, "real_time_factor_run_legged": 80.0,
                    "real_time_factor_run_legged_recorded": 72.0})
    assert r == {"run_over_bench_legged": pytest.approx(0.8),
                 "recorded_over_unrecorded_legged": pytest.approx(0.9)}


@pytest.mark.parametrize(("text", "needle"), [
    (None, "cannot read"), ("{not json", "not JSON"), ("[1, 2]", "bench --json"),
    ('{"lidar_scan_ms": "fast"}', "'lidar_scan_ms' must be a number"),
])
def test_bad_baseline_is_one_line_exit_2(text: str | None, needle: str, tmp_path: Path,
                                         one_line: Callable[..., str]) -> None:
    p = tmp_path / "base.json"
    if text is not None:
        p.write_text(text)
    assert main(["bench", "--only", "world", "--compare", str(p)]) == 2  # before measuring
    one_line(str(p), needle)


def test_compare_prints_a_ratio_per_stored_figure(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """A real (quick) world part against a stored copy of itself, scaled."""
    assert main(["bench", "--only", "world", "--quick", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    base = {k: 2 * v for k, v in figures.items()}
    p = tmp_path / "base.json"
    p.write_text(json.dumps(base))
    assert main(["bench", "--only", "world", "--quick", "--compare", str(p), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rows = {r["figure"]: r for r in out["compare"]}
    assert set(rows) == set(figures) == set(out["figures"])
    assert 0 < rows["lidar_scan_ms"]["ratio"] < 100 and rows["lidar_scan_ms"]["speedup"] > 0


def test_whole_run_figure_comes_from_the_real_runner() -> None:
    r = whole_run("planar", 3, record=True)
    assert r["sim_s"] > 3.0 and r["rtf"] > 1.0  # planar is far faster than real time
    assert r["rtf_cpu"] == pytest.approx(r["sim_s"] / r["cpu_s"])
