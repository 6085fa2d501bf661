"""Scenario files: the shipped ones load, bad ones exit 2 with one line naming file and field."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from trailblaze.sim.cli import main
from trailblaze.sim.errors import InputError
from trailblaze.sim.scenario.loading import Scenario, load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[3]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
SHIPPED = {"quick", "nominal", "lab_4x5", "lab_6x5", "forest_dense", "forest_large"}


def test_shipped_scenarios_load_and_are_documented() -> None:
    names = {p.stem for p in SCENARIOS}
    assert SHIPPED <= names
    for path in SCENARIOS:
        s = load_scenario(path)
        assert s.name == path.stem
        # The best explorer of record (issue 30: the tour beats utility on held-out worlds,
        # the learned policies beat neither; docs/LEARNED-EXPLORER.md).
        assert s.explorer.name == "tour", "shipped scenarios default to tour"
        assert path.read_text().startswith("# "), f"{path.name} needs a header comment"


def test_paper_settings() -> None:
    nominal = load_scenario(ROOT / "scenarios" / "nominal.yaml")
    assert nominal.arena.size_m == (50.0, 50.0) and nominal.arena.cell_size_m == 1.0
    assert nominal.arena.obstacles.cylinders.count == 45
    assert nominal.arena.obstacles.cylinders.radius_m == (1.0, 3.0)
    assert nominal.robot.lidar.range_m == 5.0
    for name, size in (("lab_4x5", (4.0, 5.0)), ("lab_6x5", (6.0, 5.0))):
        lab = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
        assert lab.arena.size_m == size and lab.robot.lidar.range_m == 2.12
        assert lab.arena.obstacles.boxes.count > 0


@pytest.mark.parametrize("name", ["lab_4x5", "lab_6x5"])
def test_the_lab_arenas_leave_no_free_cell_walled_off(name: str) -> None:
    """Seeds 103, 107, 116, 119 drew a free cell boxed in by blocks and the arena's edge
    (no 4-connected way in: the explorer can neither reach nor see it, and coverage, counted
    over every free cell, stayed under the target); such a draw is drawn again."""
    from trailblaze.policy.mapping.worlds import largest_free_region
    from trailblaze.sim.episode.runner import build_setting
    from trailblaze.sim.scenario.loading import override

    base = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    assert base.arena.connected_free
    for seed in (0, 103, 107, 116, 119):
        world = build_setting(override(base, {"seed": seed}))[0].world
        assert int(largest_free_region(world.occupied).sum()) == world.n_free, seed


BAD = {
    "unknown_key": ("name: x\narena: {sise_m: [8, 8]}\n", "arena.sise_m", "allowed: size_m"),
    "wrong_type": ("name: x\nseed: three\n", "seed", "must be an integer"),
    "out_of_range": (
        "name: x\narena:\n  obstacles:\n    cylinders: {count: -3}\n",
        "arena.obstacles.cylinders.count",
        "must be >= 0, got -3",
    ),
    "bad_choice": ("name: x\nlocomotion: wheeled\n", "locomotion", "'legged' or 'planar'"),
    "malformed_yaml": ("name: x\narena: {size_m: [8, 8\n", None, "malformed YAML"),
    "not_a_mapping": ("- 1\n- 2\n", None, "must be a mapping"),
    "start_outside": ("name: x\nstart: [9, 1]\n", "start", "outside the 8 x 8 grid"),
    "min_above_max": (
        "name: x\narena: {obstacles: {cylinders: {radius_m: [2, 1]}}}\n",
        "arena.obstacles.cylinders.radius_m",
        "min <= max",
    ),
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_bad_scenario_exits_2_with_one_line(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text, field, words = BAD[kind]
    path = tmp_path / f"{kind}.yaml"
    path.write_text(text)
    assert main(["run", str(path), "--no-progress", "--rrd", str(tmp_path / "r.rrd")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"{path}: " in err
    if field:
        assert f": {field}: " in err
    assert words in err
    assert not (tmp_path / "r.rrd").exists()


def test_missing_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "nope.yaml"
    assert main(["run", str(path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{path}: no such file" in err


def test_start_in_obstacle_names_start(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "blocked.yaml"
    path.write_text(
        "name: blocked\nstart: [2, 2]\narena:\n  obstacles:\n    explicit:\n"
        "      - {shape: cylinder, center_m: [2.5, 2.5], radius_m: 0.4}\n"
    )
    assert main(["run", str(path), "--no-progress", "--rrd", str(tmp_path / "r.rrd")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: start: " in err and "inside an obstacle" in err


def test_bad_override_names_option(capsys: pytest.CaptureFixture[str]) -> None:
    quick = str(ROOT / "scenarios" / "quick.yaml")
    assert main(["run", quick, "--max-decisions", "0", "--no-progress"]) == 2
    assert "--max-decisions" in capsys.readouterr().err
    assert main(["run", quick, "--explorer", "greedy-bfs", "--no-progress"]) == 2
    assert "--explorer" in capsys.readouterr().err


def test_real_process_exit_code(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nlimits: {target_coverage: 1.5}\n")
    proc = subprocess.run(
        [sys.executable, "-m", "sim", "run", str(path)], capture_output=True, text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"trailblaze run: error: {path}: limits.target_coverage: must be <= 1.0, got 1.5"
    ]


def test_schema_documents_every_field(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "--schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert set(schema["properties"]) == set(Scenario.model_fields)
    for name, model in schema["$defs"].items():
        for field, spec in model.get("properties", {}).items():
            assert spec.get("description"), f"{name}.{field} has no description"


def test_parse_rejects_unknown_keys_everywhere() -> None:
    with pytest.raises(InputError, match=r"f.yaml: robot.lidar.rays: unknown key"):
        parse_scenario({"name": "x", "robot": {"lidar": {"rays": 3}}}, "f.yaml")
    with pytest.raises(InputError, match=r"explorer.checkpoint: only for sga"):
        parse_scenario({"name": "x", "explorer": {"name": "frontier", "checkpoint": "a.pt"}})


def test_odd_unknown_key_stays_on_one_line() -> None:
    """A key with a newline (found by tests/test_fuzz.py) is quoted in the field path."""
    with pytest.raises(InputError) as err:
        parse_scenario({"name": "x", "arena": {"obstacles": {"\n": 1}}}, "f.yaml")
    assert str(err.value) == ('f.yaml: arena.obstacles."\\n": unknown key; allowed: cylinders, '
                              "boxes, explicit")
