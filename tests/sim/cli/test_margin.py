"""``trailblaze margin``: bisection over whole runs with a suite's criteria, margin.json and
its plot, reuse of finished runs, the validate report's margins section, bad input exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from trailblaze.resources import SCENARIOS_DIR
from trailblaze.sim.cli import main
from trailblaze.sim.errors import InputError
from trailblaze.sim.gate.margin import MARGIN_KEYS, margins_markdown, parse_vary

SUITE = """\
name: tiny
runs:
  - {scenario: %s, seeds: "0:2", locomotion: planar, max_decisions: 4}
criteria: {min_coverage: 0.45, max_collisions_per_run: 0, max_falls: 0}
"""


def _suite(tmp_path: Path) -> Path:
    p = tmp_path / "tiny.yaml"
    p.write_text(SUITE % (SCENARIOS_DIR / "quick.yaml"), encoding="utf-8")
    return p


def test_the_margin_of_the_lidar_range_is_bracketed_by_a_pass_and_a_fail(
        tmp_path: Path) -> None:
    out = tmp_path / "m"
    args = ["margin", "frontier", "--scenario", str(SCENARIOS_DIR / "quick.yaml"), "--seeds",
            "0:1", "--vary", "robot.lidar.range_m=5:0.3", "--suite", str(_suite(tmp_path)),
            "--tolerance", "1.2", "--out", str(out)]
    assert main(args) == 0
    doc = json.loads((out / "margin.json").read_text())
    assert all(k in doc for k in MARGIN_KEYS)
    assert (doc["key"], doc["lo"], doc["hi"]) == ("robot.lidar.range_m", 5.0, 0.3)
    good, bad = doc["passes_up_to"], doc["fails_at"]
    assert good is not None and bad is not None and bad < good  # searched downwards
    assert abs(good - bad) <= 1.2 + 1e-9
    by_value = {lv["value"]: lv for lv in doc["levels"]}
    assert by_value[good]["passed"] and not by_value[bad]["passed"]
    assert by_value[bad]["failures"][0]["criterion"] == "min_coverage"
    # Monotone as searched: every passing level lies above every failing one.
    assert min(v for v, lv in by_value.items() if lv["passed"]) > max(
        v for v, lv in by_value.items() if not lv["passed"])
    assert (out / "margin.png").stat().st_size > 0
    run = by_value[good]["runs"][0]
    first = (out / run["summary_file"]).stat().st_mtime_ns
    assert main(args) == 0  # again: the stored runs are reused
    assert (out / run["summary_file"]).stat().st_mtime_ns == first
    report_dir = tmp_path / "report"
    (report_dir / "margins" / "range").mkdir(parents=True)
    (report_dir / "margins" / "range" / "margin.json").write_text(json.dumps(doc))
    text = margins_markdown(report_dir)
    assert "## Margins to failure" in text and f"passes up to {good:.6g}" in text
    assert margins_markdown(tmp_path / "nothing") == ""


@pytest.mark.parametrize(("args", "needle"), [
    (["--vary", "robot.actuation.latency_s=0"], "--vary: must be KEY=LO:HI"),
    (["--vary", "robot.actuation.latency_s=0:0.5"], "must be <= 0.2"),
    (["--vary", "robot.nothing=0:1"], "--vary"),
    (["--vary", "robot.actuation.latency_s=0:0.1", "--seeds", "3:1"], "--seeds"),
    (["--vary", "robot.actuation.latency_s=0:0.1", "--scenario", "nope"], "--scenario"),
    (["--vary", "robot.actuation.latency_s=0:0.1", "--set", "robot.controller=wheels"],
     "--set robot.controller"),
    (["--vary", "robot.actuation.latency_s=0:0.1", "--set", "robot.actuation.latency_s=0.02"],
     "--set robot.actuation.latency_s"),
])
def test_bad_margin_input_exits_2_naming_the_option(args: list[str], needle: str,
                                                    tmp_path: Path, one_line,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    base = ["margin", "utility", "--scenario", "realism/hardware_like"]
    assert main(base + args) == 2
    one_line(needle)
    assert not (tmp_path / "runs").exists()


def test_set_fields_reach_every_level_and_the_command(tmp_path: Path) -> None:
    out = tmp_path / "m"
    assert main(["margin", "frontier", "--scenario", str(SCENARIOS_DIR / "quick.yaml"),
                 "--seeds", "0:1", "--vary", "robot.lidar.range_m=5:0.3", "--suite",
                 str(_suite(tmp_path)), "--tolerance", "4", "--out", str(out),
                 "--set", "robot.lidar.beams=90"]) == 0
    doc = json.loads((out / "margin.json").read_text())
    assert "--set=robot.lidar.beams=90" in doc["command"]
    for lv in doc["levels"]:
        s = json.loads((out / lv["runs"][0]["summary_file"]).read_text())
        assert s["scenario_effective"]["robot"]["lidar"]["beams"] == 90
        assert s["margin"]["overrides"]["robot.lidar.beams"] == 90


def test_parse_vary() -> None:
    assert parse_vary("a.b=0:0.12") == ("a.b", 0.0, 0.12)
    with pytest.raises(InputError):
        parse_vary("a.b=1:1")
