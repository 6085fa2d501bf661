"""The command line's conventions: --version, -v / -q, --json, examples in every --help,
shipped scenarios by name, --set overrides, and one clear line for each bad input."""

from __future__ import annotations

import json
import re
import typing
from pathlib import Path

import pytest

import trailblaze
from trailblaze.policy.explorers.registry import EXPLORER_NAMES
from trailblaze.resources import shipped_scenarios
from trailblaze.sim.cli import COMMANDS, main
from trailblaze.sim.cli.options import EXPLORER_CHOICES, LOCOMOTION_CHOICES
from trailblaze.sim.go1.model import RobotMode
from trailblaze.sim.scenario.loading import Scenario, load_scenario
from trailblaze.sim.scenario.model import LOCOMOTION_MODES

ROOT = Path(__file__).resolve().parents[3]
FAST = ["--explorer", "frontier", "--locomotion", "planar", "--max-decisions", "2",
        "--no-progress"]


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip() == f"trailblaze {trailblaze.__version__}"


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_every_help_ends_with_examples(command: str | None,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        main([command, "--help"] if command else ["--help"])
    assert e.value.code == 0
    last = capsys.readouterr().out.rstrip().split("\n\n")[-1]
    assert last.startswith("examples:\n  trailblaze"), last


def test_choices_have_one_definition() -> None:
    assert EXPLORER_CHOICES == EXPLORER_NAMES
    assert LOCOMOTION_CHOICES == LOCOMOTION_MODES == typing.get_args(RobotMode)
    model = Scenario.model_fields["explorer"].annotation  # registered names, or a plugin spec
    assert all(model(name=n).name == n for n in (*EXPLORER_NAMES, "pkg.mod:Attr", "f.py:A"))
    with pytest.raises(ValueError, match=f"must be one of {', '.join(EXPLORER_NAMES)}, or a "
                       "plugin"):
        model(name="oracle")


def test_scenarios_lists_the_shipped_ones(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenarios", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows] == list(shipped_scenarios())
    quick = next(r for r in rows if r["name"] == "quick")
    assert quick["arena_m"] == [8.0, 8.0] and quick["obstacles"] == "3 cylinders, 3 boxes"
    assert quick["description"].startswith("a small 8 x 8 m arena")
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split() == ["name", "arena", "obstacles", "description"]
    assert len(out) == 1 + len(rows)


def test_run_by_name_with_json_and_set(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # default outputs: runs/<name>/ under the current folder
    assert main(["-q", "run", "quick", *FAST, "--json", "--set", "robot.lidar.range_m=2.5",
                 "--set", "limits.target_coverage=0.5"]) == 0
    captured = capsys.readouterr()
    s = json.loads(captured.out)  # stdout holds the summary JSON and nothing else
    assert captured.err == ""  # -q: no summary lines, no bar
    assert s["decisions"] <= 2 and s["explorer"] == "frontier"
    assert s["scenario_effective"]["robot"]["lidar"]["range_m"] == 2.5
    assert s["target_coverage"] == 0.5
    written = json.loads((tmp_path / "runs" / "quick" / "summary.json").read_text())
    assert written == s
    assert (tmp_path / "runs" / "quick" / "run.rrd").is_file()


def test_progress_bar_only_on_a_terminal(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                         ) -> None:
    assert main(["run", "quick", "--explorer", "frontier", "--locomotion", "planar",
                 "--max-decisions", "2", "--rrd", str(tmp_path / "r.rrd")]) == 0
    err = capsys.readouterr().err
    assert "\r" not in err and "decisions" in err.splitlines()[0]


@pytest.mark.parametrize(("args", "needles"), [
    (["run", "nosuch"], ["nosuch: no such file and no shipped scenario", "nominal, quick"]),
    (["run", "quick", "--explorer", "./nope.pt"], ["run: error: --explorer: no checkpoint file "
                                                   "'./nope.pt'", "sga, sga-paper"]),
    (["run", "quick", "--explorer", "oracle"], ["--explorer: unknown explorer 'oracle'; allowed: "
                                                + ", ".join(EXPLORER_NAMES)]),
    (["run", "quick", "--set", "arena.obstacles.cylinders.count=-3"],
     ["--set arena.obstacles.cylinders.count: must be >= 0, got -3"]),
    (["run", "quick", "--set", "arena.sise_m=[4, 4]"],
     ["--set arena.sise_m: unknown key; allowed: size_m, cell_size_m"]),
    (["run", "quick", "--set", "robot.lidr.beams=3"],
     ["--set robot.lidr.beams: unknown key 'lidr'; allowed: model, lidar, footprint_m"]),
    (["run", "quick", "--set", "locomotion=wheeled"],
     ["--set locomotion: must be one of 'legged' or 'planar', got \"wheeled\""]),
    (["run", "quick", "--set", "seed"], ["--set: expected KEY=VALUE"]),
    (["run", "quick", "--set", "seed.x=1"], ["--set seed.x: seed is a value, not a section"]),
    (["run", "quick", "--set", "explorer.name=sga", "--set", "explorer.checkpoint=gone.pt"],
     ["--set explorer.checkpoint: checkpoint 'gone.pt' does not exist"]),
    (["run", "quick", "--set", "explorer.checkpoint=gone.pt"],  # quick's tour has none
     ["--set explorer.checkpoint: only for sga / sga-paper, not 'tour'"]),
    (["run", "quick", "--max-decisions", "0"],
     ["--max-decisions (limits.max_decisions): must be >= 1, got 0"]),
    (["sweep", "quick", "--seeds", "0:1", "--set", "seed=3"], ["--set seed: the seed of each"]),
    (["sweep", "quick", "--seeds", "0:1", "--explorer", "./nope.pt"],
     ["--explorer: no checkpoint"]),
    (["sweep", "quick", "--seeds", "0:1", "--set", "limits.max_decisions=0"],
     ["quick: --set limits.max_decisions: must be >= 1"]),
    (["eval", "--explorer", "orcale"], ["--explorer: unknown explorer 'orcale'; allowed: sga"]),
])
def test_bad_option_names_the_option(one_line, args: list[str], needles: list[str], tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str],
                                     monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    one_line(*needles)
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize(("text", "needle"), [
    ("", "the file is empty (or only comments); expected a mapping of keys with at least a name"),
    ("# only a comment\n", "the file is empty"),
    ("name: x\nlimits: &l {max_decisions: 3}\n", "YAML anchors and aliases (&name, *name) are "
     "not allowed (line 2, column 9)"),
    ("name: x\nbase: &b 3\nseed: *b\n", "YAML anchors and aliases"),
    ("- 1\n", "must be a mapping of keys (name, seed, arena, ...), got a list"),
])
def test_file_problems_are_said_plainly(one_line, text: str, needle: str, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "s.yaml"
    p.write_text(text)
    assert main(["run", str(p), "--no-progress"]) == 2
    line = one_line(f"{p}: {needle}")
    assert "malformed" not in line and "NoneType" not in line


def test_scenarios_doc_names_every_field() -> None:
    """docs/SCENARIOS.md's field table has a row for every field of the models."""
    doc = (ROOT / "docs" / "SCENARIOS.md").read_text(encoding="utf-8")
    table = doc.split("\n## Fields\n", 1)[1].split("\n## ", 1)[0]
    rows = set(re.findall(r"^\| `([a-z_.]+)` \|", table, re.M))

    def paths(model: type, prefix: str = "") -> set[str]:
        out = set()
        for name, f in model.model_fields.items():
            sub = next((a for a in (f.annotation, *typing.get_args(f.annotation))
                        if isinstance(a, type) and hasattr(a, "model_fields")), None)
            if sub is not None and name != "explicit":
                out |= paths(sub, f"{prefix}{name}.")
            else:
                out.add(prefix + name)
        return out

    want = paths(Scenario)
    assert want - rows == set(), "undocumented fields"
    assert rows - want == set(), "documented fields that do not exist"
    for shipped in shipped_scenarios().values():
        load_scenario(shipped)


def test_json_to_a_reader_that_goes_away_is_no_traceback(tmp_path: Path) -> None:
    """``trailblaze run --json | head -c 20``: the summary is written, no BrokenPipe trace."""
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "trailblaze", "-q", "run", "quick", "--locomotion", "planar",
         "--max-decisions", "1", "--json", "--summary", str(tmp_path / "s.json")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path)
    assert proc.stdout is not None and proc.stderr is not None
    assert proc.stdout.read(20)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0
    assert "Traceback" not in err
    assert (tmp_path / "s.json").is_file()
