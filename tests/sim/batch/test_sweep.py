"""Sweeps: process and Ray backends, the results table, resumption, failing runs recorded."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import pytest

from trailblaze.sim.batch.sweep import (
    RESULT_COLUMNS,
    field_overrides,
    parse_seeds,
    plan,
    result_path,
    run_sweep,
)
from trailblaze.sim.cli import main

TINY = """\
name: {name}
seed: 0
arena:
  size_m: [6.0, 6.0]
  obstacles:
    cylinders: {{count: 2, radius_m: [0.3, 0.5], height_m: 1.0}}
robot:
  lidar: {{beams: 90, range_m: 2.5}}
start: random
explorer: {explorer}
locomotion: planar
limits: {{target_coverage: 0.99, max_decisions: 3}}
"""


RING = """\
    explicit:
      - {shape: box, center_m: [1.5, 0.5], half_extent_m: [1.4, 0.4]}
      - {shape: box, center_m: [1.5, 2.5], half_extent_m: [1.4, 0.4]}
      - {shape: box, center_m: [0.5, 1.5], half_extent_m: [0.4, 0.4]}
      - {shape: box, center_m: [2.5, 1.5], half_extent_m: [0.4, 0.4]}
"""


def _scenario(tmp_path: Path, name: str = "tiny", explorer: str = "{name: frontier}") -> Path:
    p = tmp_path / f"{name}.yaml"
    p.write_text(TINY.format(name=name, explorer=explorer))
    return p


def _csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows


def test_parse_seeds() -> None:
    assert parse_seeds("0:3") == range(0, 3)
    assert parse_seeds("7") == range(7, 8)
    for bad in ("3:3", "a:b", "-1:2", "5:1", ""):
        with pytest.raises(Exception, match="--seeds"):
            parse_seeds(bad)


def test_process_sweep_records_failures_and_resumes(tmp_path: Path) -> None:
    good = _scenario(tmp_path)
    # A start boxed in by a ring of boxes: detected when the run builds its arena.
    broken = tmp_path / "broken.yaml"
    broken.write_text(TINY.format(name="broken", explorer="{name: frontier}").replace(
        "start: random", "start: [1, 1]").replace("obstacles:\n", "obstacles:\n" + RING))
    out = tmp_path / "out"
    specs = plan([good, broken], range(2), field_overrides(max_decisions=2), out)
    first = run_sweep(specs, out, workers=2, progress=False, handle_signals=False)
    assert first.ran == 4 and first.skipped == 0 and first.exit_code == 1
    rows = _csv(out / "results.csv")
    assert list(rows[0]) == list(RESULT_COLUMNS)
    assert [(r["scenario"], r["seed"], r["status"]) for r in rows] == [
        ("broken", "0", "error"), ("broken", "1", "error"),
        ("tiny", "0", "budget_spent"), ("tiny", "1", "budget_spent")]
    assert all("boxed in" in r["error"] for r in rows[:2])
    assert all(r["error"] == "" and r["decisions"] == "2" for r in rows[2:])
    assert rows[2]["coverage"] != rows[3]["coverage"] or rows[2]["sim_time_s"] != rows[3][
        "sim_time_s"], "seeds override the scenario's seed"
    summary = json.loads((out / "summary.json").read_text())
    tiny = summary["scenarios"]["tiny"]
    assert tiny["runs"] == 2 and tiny["status"]["budget_spent"] == 2
    assert tiny["decisions"] == {"median": 2.0, "q1": 2.0, "q3": 2.0}
    assert summary["scenarios"]["broken"]["coverage"]["median"] is None
    one = json.loads(result_path(out, "tiny", 1).read_text())
    assert one["seed"] == 1 and one["status"] == "budget_spent" and one["sweep"]["seed"] == 1

    # Resumed: everything finished is reused, nothing runs.
    second = run_sweep(specs, out, workers=2, progress=False, handle_signals=False)
    assert second.skipped == 4 and second.ran == 0
    assert _csv(out / "results.csv") == rows

    # An interrupted result, a torn temp file and a changed override are not reused.
    p = result_path(out, "tiny", 0)
    p.write_text(p.read_text().replace('"status": "budget_spent"', '"status": "interrupted"'))
    (p.parent / ".0.json.123.tmp").write_text('{"status": "budg')
    third = run_sweep(specs, out, workers=1, progress=False, handle_signals=False)
    assert third.ran == 1 and third.skipped == 3
    assert json.loads(p.read_text())["status"] == "budget_spent"
    other = plan([good], range(1), field_overrides(max_decisions=1), out)
    fourth = run_sweep(other, out, workers=1, progress=False, handle_signals=False)
    assert fourth.ran == 1 and fourth.rows[0]["decisions"] == 1


def test_sweep_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good = _scenario(tmp_path)
    out = tmp_path / "cli"
    argv = ["sweep", str(good), "--seeds", "3:5", "--workers", "2", "--out", str(out),
            "--explorer", "frontier", "--locomotion", "planar", "--max-decisions", "1",
            "--no-progress", "--recordings"]
    assert main(argv) == 0
    rows = _csv(out / "results.csv")
    assert [r["seed"] for r in rows] == ["3", "4"] and {r["status"] for r in rows} == {
        "budget_spent"}
    from trailblaze.sim.recording.writer import read_summary

    assert read_summary(out / "recordings" / "tiny" / "4.rrd")["seed"] == 4
    err = capsys.readouterr().err
    assert "2/2 runs" in err
    # Bad input: one line, exit 2.
    for bad, what in ((["--seeds", "9:2"], "--seeds"), (["--seeds", "0:2", "--workers", "0"],
                                                         "--workers"),
                      (["--seeds", "0:1", "--max-decisions", "0"], "limits.max_decisions")):
        assert main(["sweep", str(good), "--out", str(tmp_path / "bad"), *bad]) == 2
        msg = capsys.readouterr().err
        assert what in msg and msg.count("\n") == 1, msg
    assert main(["sweep", str(good), str(good), "--seeds", "0:1", "--out", str(out)]) == 2
    assert "two scenarios" in capsys.readouterr().err
    gnn = _scenario(tmp_path, "gnn", "{name: sga, checkpoint: missing.pt}")
    assert main(["sweep", str(gnn), "--seeds", "0:1", "--out", str(tmp_path / "g")]) == 2
    assert "missing.pt' does not exist" in capsys.readouterr().err
    assert not (tmp_path / "g").exists()


def test_ray_missing_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    argv = ["sweep", str(_scenario(tmp_path)), "--seeds", "0:1", "--backend", "ray",
            "--out", str(tmp_path / "o"), "--no-progress"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "Ray is not installed" in err and err.count("\n") == 1


@pytest.mark.slow
def test_ray_backend_local(tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="Ray is optional: pip install 'trailblaze[ray]'")
    good = _scenario(tmp_path)
    out = tmp_path / "ray"
    specs = plan([good], range(2), field_overrides(max_decisions=2), out)
    res = run_sweep(specs, out, backend="ray", workers=2, progress=False, handle_signals=False)
    assert res.exit_code == 0 and res.ran == 2
    assert [r["status"] for r in res.rows] == ["budget_spent"] * 2
    procs = plan([good], range(2), field_overrides(max_decisions=2), tmp_path / "proc")
    ref = run_sweep(procs, tmp_path / "proc", workers=2, progress=False, handle_signals=False)
    same = ("coverage", "decisions", "collisions", "sim_time_s")
    assert [[r[k] for k in same] for r in res.rows] == [[r[k] for k in same] for r in ref.rows]


def test_summary_quartiles_are_run_values() -> None:
    """Medians and quartiles are those of the grid-world evaluation (numpy's ``lower``):
    always one run's own figure, never an interpolation between two runs."""
    from trailblaze.sim.batch.sweep import summarize

    rows = [{"scenario": "s", "seed": i, "status": "budget_spent", "decisions": d,
             "coverage": None if i == 4 else 0.5, "interventions": 0, "collisions": 0,
             "sim_time_s": 1.0, "wall_time_s": 1.0, "real_time_factor": 1.0}
            for i, d in enumerate((10, 20, 30, 40, 50))]
    rows.append({**rows[0], "seed": 9, "status": "error", "decisions": 1000})
    got = summarize(rows)["s"]
    assert got["decisions"] == {"median": 30.0, "q1": 20.0, "q3": 40.0}
    rows[4]["status"] = "interrupted"
    assert summarize(rows)["s"]["decisions"] == {"median": 20.0, "q1": 10.0, "q3": 30.0}
    assert got["coverage"]["median"] == 0.5  # missing figures are left out
