"""``trailblaze study robustness``: a tiny real study (quick arena, planar, real MuJoCo runs)
writes its files with the contract's keys, its levels change the runs, it resumes, and bad
options exit 2 with one line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from trailblaze import contracts as C
from trailblaze.sim.cli import main
from trailblaze.sim.study.robustness import METRICS


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[str]]:
    """Four conditions (ideal, LiDAR noise 0.1, drift 0 and 0.1) x 2 explorers x 2 seeds."""
    out = tmp_path_factory.mktemp("study")
    args = ["-q", "study", "robustness", "--scenario", "quick", "--seeds", "0:2",
            "--explorers", "frontier,utility", "--lidar-levels", "0,0.1",
            "--localization-levels", "0,0.1", "--max-decisions", "6", "--workers", "2",
            "--no-progress", "--out", str(out), "--figures", str(out / "figs")]
    assert main(args) == 0
    return out, args


def _runs(out: Path, label: str) -> dict[int, dict]:
    return {int(p.stem): json.loads(p.read_text()) for p in (out / "runs" / label).glob("*.json")}


def test_writes_the_files_with_the_keys(tiny: tuple[Path, list[str]]) -> None:
    out, _ = tiny
    data = json.loads((out / "study.json").read_text())
    assert C.problems(data, C.StudyFile) == []
    assert data["command"].startswith("trailblaze study robustness --scenario quick --seeds 0:2 ")
    assert "--max-decisions 6" in data["command"] and data["command"].endswith(str(out))
    assert data["complete"] and data["runs"] == data["runs_with_results"] == 16
    assert [lv["condition"] for lv in data["axes"]["lidar"]] == ["ideal", "lidar-0.1"]
    assert [lv["level"] for lv in data["axes"]["localization"]] == ["ground truth", "0", "0.1"]
    assert data["axes"]["lidar"][1]["overrides"] == {"robot.lidar.noise_std_m": 0.1,
                                                     "robot.lidar.dropout": 0.05}
    assert set(data["conditions"]) == {"ideal", "lidar-0.1", "drift-0", "drift-0.1"}
    for by_explorer in data["conditions"].values():
        assert set(by_explorer) == {"frontier", "utility"}
        for c in by_explorer.values():
            assert c["runs"] == 2 and c["seeds"] == [0, 1] and c["status"]["error"] == 0
            assert {"falls", "collision_events", *METRICS} <= set(c)
            assert set(c["coverage"]) == {"median", "q1", "q3"}
            assert 0 < c["coverage"]["q1"] <= c["coverage"]["median"] <= c["coverage"]["q3"]
    md = (out / "study.md").read_text()
    assert "| 0.1 | utility | 2 |" in md and "ground truth" in md
    for axis in ("lidar", "localization"):
        for d in (out, out / "figs"):
            assert (d / f"robustness_{axis}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # every run is filed under its own label, and the summary's scenario name says it
    run = _runs(out, "quick.drift-0.1.utility")[1]
    assert run["scenario"] == "quick.drift-0.1.utility" and run["explorer"] == "utility"


def test_levels_change_the_runs(tiny: tuple[Path, list[str]]) -> None:
    out, _ = tiny
    for e in ("frontier", "utility"):
        truth, d0, d1 = (_runs(out, f"quick.{c}.{e}") for c in ("ideal", "drift-0", "drift-0.1"))
        for seed in (0, 1):
            err = [r[seed]["pose_error_m"]["median"] for r in (truth, d0, d1)]
            assert err[0] == 0.0 < err[1] < err[2], (e, seed, err)
            assert d1[seed]["scenario_effective"]["robot"]["localization"]["drift_m_per_m"] == 0.1
        noisy = _runs(out, f"quick.lidar-0.1.{e}")
        assert noisy[0]["scenario_effective"]["robot"]["lidar"]["noise_std_m"] == 0.1
        # range noise and dropout reach the map: the runs differ from the ideal ones somewhere
        assert any(noisy[s]["coverage_at_decision"] != truth[s]["coverage_at_decision"]
                   or noisy[s]["min_clearance_m"] != truth[s]["min_clearance_m"]
                   for s in (0, 1))


def test_resumes_without_running_again(tiny: tuple[Path, list[str]]) -> None:
    out, args = tiny
    files = sorted((out / "runs").rglob("*.json"))
    before = {p: p.stat().st_mtime_ns for p in files}
    first = json.loads((out / "study.json").read_text())["conditions"]
    assert main(args) == 0
    assert {p: p.stat().st_mtime_ns for p in files} == before
    assert json.loads((out / "study.json").read_text())["conditions"] == first


@pytest.mark.parametrize(("option", "value", "needles"), [
    ("--lidar-levels", "0,2", ["--lidar-levels", "[0, 1]", "'2'"]),
    ("--localization-levels", "0.1,gps", ["--localization-levels", "odometry", "'gps'"]),
    ("--explorers", "sga,nope", ["--explorers", "'nope'", "sga-paper"]),
    ("--axes", "lidar,imu", ["--axes", "'imu'", "localization"]),
    ("--set", "robot.localization.mode=noisy", ["--set robot.localization.mode"]),
    ("--seeds", "5:2", ["--seeds"]),
    ("--max-decisions", "0", ["--max-decisions", ">= 1"]),
])
def test_bad_option_exits_2_with_one_line(one_line, tmp_path: Path, option: str, value: str,
                                          needles: list[str]) -> None:
    out = tmp_path / "never"
    assert main(["study", "robustness", "--scenario", "quick", option, value,
                 "--out", str(out)]) == 2
    one_line(*needles)
    assert not out.exists()


def _png_width(path: Path) -> int:
    return int.from_bytes(path.read_bytes()[16:20], "big")


def test_a_legged_study_plots_its_falls(tiny: tuple[Path, list[str]], tmp_path: Path) -> None:
    from trailblaze.sim.study.report import plot_axis

    out, _ = tiny
    data = json.loads((out / "study.json").read_text())
    planar = _png_width(plot_axis(data, "lidar", tmp_path / "planar.png"))
    data["changes"] = {**data.get("changes", {}), "locomotion": "legged"}
    legged = _png_width(plot_axis(data, "lidar", tmp_path / "legged.png"))
    assert legged == pytest.approx(planar * 4 / 3, rel=0.02)  # a fourth panel: falls
