"""The pre-hardware gate (``trailblaze validate``): suite validation, a passing and a failing
gate end to end on real planar physics runs, and reports a browser can open."""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from html.parser import HTMLParser
from pathlib import Path

import pytest

from trailblaze.resources import SUITES_DIR, shipped_scenarios, shipped_suites
from trailblaze.sim.cli import main
from trailblaze.sim.errors import InputError
from trailblaze.sim.gate.suite import CRITERIA, load_suite

FRONTIER = {"explorer.name": "frontier", "explorer.checkpoint": None}
TINY = """\
name: tiny
runs:
  - {{scenario: quick, seeds: "0:2", locomotion: planar, max_decisions: {decisions}}}
criteria: {criteria}
"""
PASSING = "{max_collisions_per_run: 0, max_falls: 0, min_coverage: 0.3}"


def _suite(tmp_path: Path, text: str, name: str = "suite.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_default_suite_is_shipped_and_no_scenario() -> None:
    assert shipped_suites()["default"] == SUITES_DIR / "default.yaml"
    assert not any(name.startswith("suites") for name in shipped_scenarios())
    suite = load_suite("default", FRONTIER)
    assert {e.label for e in suite.entries} >= {"lab_4x5", "lab_6x5"}
    c = suite.model.criteria
    assert (c.max_collisions_per_run, c.max_falls, c.max_error_runs) == (0, 0, 0)
    assert all(e.criteria.max_collisions_per_run == 0 for e in suite.entries)


def test_the_hardware_suite_is_shipped_legged_and_realistic() -> None:
    suite = load_suite("hardware", FRONTIER)
    assert {e.label for e in suite.entries} == {"hardware_like", "lab_4x5_noisy",
                                                 "lab_6x5_noisy", "rough", "slope", "step"}
    assert all(e.overrides.get("locomotion") == "legged" for e in suite.entries)
    kinds = {e.label: e.overrides.get("arena.terrain.kind") for e in suite.entries}
    assert (kinds["slope"], kinds["step"]) == ("slope", "steps")
    c = suite.model.criteria
    assert (c.max_collisions_per_run, c.max_falls, c.max_error_runs) == (0, 0, 0)


@pytest.mark.parametrize(("text", "needles"), [
    ("name: s\nruns: [{scenario: quick, seeds: '0:2', speed: 3}]\ncriteria: {max_falls: 0}\n",
     ["runs[0].speed", "unknown key", "allowed: scenario, seeds"]),
    ("name: s\nruns: [{scenario: no_such_place, seeds: '0:2'}]\ncriteria: {max_falls: 0}\n",
     ["runs[0].scenario", "no_such_place", "shipped: ", "quick"]),
    ("name: s\nruns: [{scenario: quick, seeds: '5:2'}]\ncriteria: {max_falls: 0}\n",
     ["runs[0].seeds", "0 <= A < B"]),
    ("name: s\nruns: [{scenario: quick, seeds: '0:2'}]\ncriteria: {max_crashes: 0}\n",
     ["criteria.max_crashes", "unknown key", "max_collisions_per_run"]),
    ("name: s\nruns: [{scenario: quick, seeds: '0:2'}]\ncriteria: {min_coverage: 1.5}\n",
     ["criteria.min_coverage", "1.5"]),
    ("name: s\nruns: [{scenario: quick, seeds: '0:2'}]\ncriteria: {}\n",
     ["criteria", "at least one criterion"]),
    ("name: s\nruns: [{scenario: quick, seeds: '0:2', locomotion: wheels}]\n"
     "criteria: {max_falls: 0}\n", ["runs[0].locomotion", "wheels"]),
    ("name: s\nruns: [{scenario: quick, seeds: '0:2', set: {arena.nope: 1}}]\n"
     "criteria: {max_falls: 0}\n", ["runs[0].set.arena.nope", "unknown key"]),
    ("name: s\nruns: [{scenario: quick, seeds: '0:2', set: {seed: 4}}]\n"
     "criteria: {max_falls: 0}\n", ["runs[0].set.seed"]),
    ("name: s\nruns: [{scenario: quick, seeds: '0:2'}, {scenario: quick, seeds: 3}]\n"
     "criteria: {max_falls: 0}\n", ["runs[1].name", "two runs are labelled 'quick'"]),
    ("name: s\ncriteria: {max_falls: 0}\n", ["runs", "required field is missing"]),
    ("- just\n- a list\n", ["must be a mapping"]),
])
def test_bad_suite_is_one_line_exit_2(one_line, text: str, needles: list[str], tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    p = _suite(tmp_path, text)
    assert main(["validate", "frontier", "--suite", str(p), "--out",
                 str(tmp_path / "out"), "--no-progress"]) == 2
    one_line(str(p), *needles)
    assert not (tmp_path / "out").exists(), "nothing runs on bad input"


@pytest.mark.parametrize(("args", "needles"), [
    (["no_such_explorer"], ["EXPLORER", "unknown explorer", "frontier"]),
    (["frontier", "--suite", "no_such_suite"], ["--suite", "shipped: default"]),
    (["frontier", "--workers", "0"], ["--workers", ">= 1"]),
])
def test_bad_option_is_one_line_exit_2(one_line, args: list[str], needles: list[str],
                                       tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", *args, "--out", str(tmp_path / "out")]) == 2
    one_line(*needles)


def test_a_relative_scenario_path_and_run_criteria(tmp_path: Path) -> None:
    (tmp_path / "own").mkdir()
    shutil.copy(shipped_scenarios()["quick"], tmp_path / "own" / "mine.yaml")
    p = _suite(tmp_path, "name: s\nruns:\n  - {scenario: own/mine.yaml, seeds: 4, name: a, "
               "criteria: {min_coverage: 0.2}}\n  - {scenario: quick, seeds: '0:3', "
               "set: {arena.obstacles.cylinders.count: 1}}\n"
               "criteria: {min_coverage: 0.9, max_falls: 0}\n")
    a, b = load_suite(p, FRONTIER).entries
    assert a.scenario_path == tmp_path / "own" / "mine.yaml" and list(a.seeds) == [4]
    assert (a.criteria.min_coverage, a.criteria.max_falls) == (0.2, 0)
    assert b.criteria.min_coverage == 0.9 and b.label == "quick"
    assert b.overrides["arena.obstacles.cylinders.count"] == 1
    with pytest.raises(InputError, match="EXPLORER|no checkpoint"):
        from trailblaze.sim.cli.options import explorer_fields
        explorer_fields("missing/policy.pt")


def _check_html(page: Path) -> str:
    """Well-formed (every tag closed in order) and every local reference exists."""
    text = page.read_text(encoding="utf-8")
    refs: list[str] = []
    stack: list[str] = []
    void = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta",
            "source", "track", "wbr"}  # HTML's void elements: no end tag

    class Checker(HTMLParser):
        def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
            refs.extend(v for k, v in attrs if k in ("href", "src") and v)
            if tag not in void:
                stack.append(tag)

        def handle_endtag(self, tag: str) -> None:
            assert stack and stack[-1] == tag, f"</{tag}> closes {stack[-1:]}"
            stack.pop()

    Checker().feed(text)
    assert stack == [], f"unclosed {stack}"
    for ref in refs:
        if ref.startswith("data:image/png;base64,"):
            continue
        assert not re.match(r"^[a-z]+://", ref), f"external reference {ref}"
        assert (page.parent / ref).is_file(), f"{ref} does not exist"
    return text


def test_frontier_passes_a_tiny_suite(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                      ) -> None:
    p = _suite(tmp_path, TINY.format(decisions=6, criteria=PASSING))
    out = tmp_path / "out"
    assert main(["validate", "frontier", "--suite", str(p), "--out", str(out), "--workers",
                 "2"]) == 0
    err = capsys.readouterr().err
    assert "PASS" in err
    # stderr is no terminal: no bar, one line per finished run (entry, seed, status, coverage,
    # collisions, seconds).
    runs = [ln for ln in err.splitlines() if ln.startswith("validate: [")]
    assert len(runs) == 2 and all(re.fullmatch(
        r"validate: \[[12]/2\] quick seed [01]: \w+, coverage \d\.\d{3}, \d+ collisions, "
        r"\d+\.\d s", ln) for ln in runs), runs
    md = (out / "report.md").read_text()
    assert md.index("**PASS") < md.index("## Criteria") < md.index("## Coverage per decision")
    for section in ("## Collisions and falls per run", "## Worst run", "## Runs",
                    "## Provenance", "sha256", "trailblaze validate frontier",
                    "min_clearance_m", "built-in: identified by the trailblaze version"):
        assert section in md
    assert "## Failing runs" not in md
    assert md.count("| quick | ") == 2 + 1  # two runs and the criteria row
    for f in ("coverage.png", "safety.png", "worst_run.png"):
        assert (out / "figures" / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"figures/{f}" in md
    text = _check_html(out / "report.html")
    assert 'class="verdict PASS"' in text and "recordings/quick/1.rrd" in text
    assert text.count("data:image/png;base64,") == 3


def test_random_fails_a_coverage_demand_and_the_report_says_where(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = _suite(tmp_path, TINY.format(decisions=3, criteria="{max_collisions_per_run: 0, "
                                     "min_coverage: 0.9}"))
    out = tmp_path / "out"
    assert main(["validate", "random", "--suite", str(p), "--out", str(out), "--workers", "2",
                 "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "FAIL" in err and "min_coverage in quick" in err
    md = (out / "report.md").read_text()
    head = md.split("## Criteria")[0]
    assert "**FAIL: min_coverage in quick (2 of 2 runs)**" in head
    assert "| min_coverage | quick | 0, 1 |" in head
    assert "coverage < 0.9 (seed 0: " in head
    # Each failing run: why it ended, the command that reproduces it, its files and map.
    assert "## Failing runs (2)" in head and head.count("Why it ended: spent its budget") == 2
    assert "trailblaze run quick --seed 1 --explorer random --locomotion planar " \
        "--max-decisions 3" in head
    assert "[recording](recordings/quick/0.rrd)" in head
    for seed in (0, 1):
        assert (out / "figures" / f"fail_quick_{seed}.png").read_bytes()[:4] == b"\x89PNG"
    text = _check_html(out / "report.html")
    assert 'class="verdict FAIL"' in text and '<tr class="bad">' in text
    assert text.count("data:image/png;base64,") == 3 + 2


def test_report_renders_in_a_headless_browser(tmp_path: Path) -> None:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("no chromium on this machine (apt-get install chromium) to render the report")
    p = _suite(tmp_path, TINY.format(decisions=2, criteria=PASSING.replace("0.3", "0.05")))
    out = tmp_path / "out"
    assert main(["validate", "frontier", "--suite", str(p), "--out", str(out), "--workers",
                 "1", "--no-progress"]) == 0
    shot = tmp_path / "shot.png"
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                        "--no-first-run", "--disable-background-networking",
                        "--disable-component-update", "--disable-sync",
                        f"--user-data-dir={profile}", f"--screenshot={shot}",
                        "--window-size=1280,2000", (out / "report.html").as_uri()],
                       check=True, capture_output=True, timeout=120)
    from matplotlib.image import imread

    img = imread(shot)
    assert img.shape[:2] == (2000, 1280)
    # The page drew something: the verdict box and figures are not a blank white page.
    assert (img[..., :3] < 0.9).mean() > 0.01


def test_every_criterion_is_documented() -> None:
    doc = (Path(__file__).resolve().parents[3] / "docs" / "VALIDATE.md").read_text()
    for c in CRITERIA:
        assert f"`{c}`" in doc, c


def test_ctrl_c_leaves_a_partial_report_exit_130(tmp_path: Path) -> None:
    import os
    import signal
    import sys
    import time

    p = _suite(tmp_path, "name: s\nruns:\n  - {scenario: quick, seeds: 0, locomotion: planar, "
               "max_decisions: 2}\n  - {scenario: nominal, seeds: 0, locomotion: planar}\n"
               "criteria: {max_collisions_per_run: 0}\n")
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[3])}
    proc = subprocess.Popen([sys.executable, "-m", "trailblaze", "validate", "frontier",
                             "--suite", str(p), "--out", str(out), "--workers", "2",
                             "--no-progress"], env=env, stderr=subprocess.PIPE, text=True)
    first = out / "runs" / "quick" / "0.json"
    deadline = time.monotonic() + 120
    while not first.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(1.0)  # the nominal run is walking now (a whole one takes minutes)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "validate: [1/2] quick seed 0: budget_spent, coverage " in err  # stderr a pipe
    md = (out / "report.md").read_text()
    assert "**INCOMPLETE: 1 of 2 runs judged (interrupted)" in md, md[:300]
    _check_html(out / "report.html")


@pytest.mark.slow  # two legged runs (one on the MPC stack) and the report: ~20-80 s on 2 cores
def test_suite_entries_name_the_stack_and_the_report_flags_disagreement(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # The same scenario and seed on both legged stacks; the mpc entry demands more coverage
    # than one decision gives, so it fails where the raibert entry passes.
    p = _suite(tmp_path, """\
name: stacks
runs:
  - {name: q_raibert, scenario: quick, seeds: 0, locomotion: legged, max_decisions: 1}
  - {name: q_mpc, scenario: quick, seeds: 0, locomotion: legged, controller: mpc,
     max_decisions: 1, criteria: {min_coverage: 1.0}}
criteria: {max_falls: 0, min_coverage: 0.05}
""")
    suite = load_suite(p, FRONTIER)
    assert [e.overrides.get("robot.controller") for e in suite.entries] == [None, "mpc"]
    out = tmp_path / "out"
    assert main(["validate", "frontier", "--suite", str(p), "--out", str(out), "--workers",
                 "2", "--no-progress"]) == 1
    md = (out / "report.md").read_text()
    assert "| q_raibert | 0 | legged/raibert |" in md and "| q_mpc | 0 | legged/mpc |" in md
    part = md.split("## Where the two stacks disagree")[1].split("## ")[0]
    assert "| quick | 0 | q_mpc: FAIL" in part and "q_raibert: ok" in part
    assert "Where the two stacks disagree" in _check_html(out / "report.html")


def test_a_bad_controller_in_a_suite_is_one_line(tmp_path: Path) -> None:
    p = _suite(tmp_path, "name: s\nruns: [{scenario: quick, seeds: 0, controller: pid}]\n"
                         "criteria: {max_falls: 0}\n")
    with pytest.raises(InputError, match=r"runs\[0\]\.controller"):
        load_suite(p, FRONTIER)
GOOD_PLUGIN = """\
from trailblaze.policy.explorers.classical import FrontierExplorer


class Mine(FrontierExplorer):
    \"\"\"Nearest frontier: explores the lab arena.\"\"\"
"""
PACING_PLUGIN = """\
import numpy as np


class Mine:
    \"\"\"The same name, edited: to and fro between the start cell and one neighbour.\"\"\"

    def reset(self, rng):
        self.first, self.out = None, True

    def act(self, view):
        if self.first is None:
            self.first = next(a for a in range(9) if a != 4 and view.feasible[a])
            self.back = int(np.flatnonzero((view.moves == -view.moves[self.first]).all(1))[0])
        a = self.first if self.out else self.back
        self.out = not self.out
        return a
"""
LAB = """\
name: lab
runs:
  - {scenario: lab_6x5, seeds: 0, locomotion: planar, max_decisions: 60}
criteria: {max_collisions_per_run: 0, min_coverage: 0.95}
"""


@pytest.mark.slow
def test_an_edited_plugin_is_validated_again_not_reused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A plugin validated, then replaced at the same path by a pacing one and validated into
    the same --out: the second call re-runs (the file's sha256 changed) and exits 1, the
    report carries the new sha256 and the `trailblaze run` line of the failing run."""
    import hashlib
    import json

    plugin = tmp_path / "my_policy.py"
    plugin.write_text(GOOD_PLUGIN)
    suite = _suite(tmp_path, LAB)
    out = tmp_path / "gate"
    args = ["validate", f"{plugin}:Mine", "--suite", str(suite), "--out", str(out),
            "--workers", "1", "--no-progress"]
    assert main(args) == 0, capsys.readouterr().err
    first = capsys.readouterr().err
    assert first.count("validate: [") == 1  # one line per finished run, stderr no terminal
    # The same file again: the run is reused, and the report says why it matched.
    assert main(args) == 0
    md = (out / "report.md").read_text()
    assert "1 runs reused from an earlier call" in md and "explorer file sha256" in md
    capsys.readouterr()

    plugin.write_text(PACING_PLUGIN)  # the same path, another policy
    sha = hashlib.sha256(plugin.read_bytes()).hexdigest()
    assert main(args) == 1
    err = capsys.readouterr().err
    assert err.count("validate: [") == 1 and "stuck" in err and "0 reused" in err
    md = (out / "report.md").read_text()
    head = md.split("## Criteria")[0]
    assert "**FAIL" in head and "max_stuck_runs" in head and "min_coverage" in head
    assert f"sha256 {sha}" in md
    assert "1 stored runs were run again: explorer_sha256 differed (1)" in md
    assert "pacing between 2 cells" in head
    line = next(ln for ln in head.splitlines() if ln.startswith("trailblaze run "))
    assert line.startswith("trailblaze run lab_6x5 --seed 0 --explorer ")
    assert f"{plugin}:Mine" in line and "--locomotion planar --max-decisions 60" in line
    s = json.loads((out / "runs" / "lab_6x5" / "0.json").read_text())
    assert s["explorer_sha256"] == sha and s["status"] == "stuck"
    # The line reproduces it: the same run, the same end.
    import shlex

    redo = tmp_path / "redo.json"
    assert main([*shlex.split(line)[1:], "--summary", str(redo)]) == 1
    again = json.loads(redo.read_text())
    assert (again["status"], again["decisions"], again["end_reason"]) == (
        s["status"], s["decisions"], s["end_reason"])
    text = _check_html(out / "report.html")
    assert "Failing runs (1)" in text and "pacing between 2 cells" in text
    assert text.count("data:image/png;base64,") == 3 + 1  # and the failing run's map
    # --fresh reuses nothing.
    assert main([*args, "--fresh"]) == 1
    assert "--fresh: every run was run again" in (out / "report.md").read_text()


def test_help_and_docs_list_every_explorer_form_and_agree_on_the_default_suite(
        capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["validate", "--help"])
    text = capsys.readouterr().out
    doc = (Path(__file__).resolve().parents[3] / "docs" / "VALIDATE.md").read_text()
    forms = ["trailblaze validate utility", "policy.pt", ".onnx", "my_pkg.policies:Mine",
             "my_policy.py:Mine"]
    for form in forms:
        assert form in text and form in doc, form
    # One go/no-go: the default suite, said in the first lines of both, with its run count.
    assert "go/no-go" in text.split("EXPLORER is")[0] and "go/no-go" in doc[:400]
    suite = load_suite("default", FRONTIER)
    runs = sum(len(e.seeds) for e in suite.entries)
    assert f"\n{runs} runs." in doc
    labels = {e.label for e in suite.entries}
    assert {"lab_4x5", "lab_6x5", "nominal", "hardware_like"} <= labels
    nominal = next(e for e in suite.entries if e.label == "nominal")
    assert "limits.max_decisions" not in nominal.overrides  # whole forest runs
    assert load_suite("quick", FRONTIER).model.name == "quick"


def test_the_explorer_identity_of_every_form(tmp_path: Path) -> None:
    """What a stored run's reuse is checked against: the sha256 of the file behind the
    explorer (a plugin file, the module file of a module:attr plugin, a checkpoint or an
    .onnx), none for a built-in baseline (the package version identifies it)."""
    import hashlib

    from trailblaze.resources import CHECKPOINT_DIR
    from trailblaze.sim.episode.build import explorer_file

    def sha(p: Path) -> str:
        return hashlib.sha256(p.read_bytes()).hexdigest()

    mine = tmp_path / "my_policy.py"
    mine.write_text(GOOD_PLUGIN)
    assert explorer_file(f"{mine}:Mine") == (mine.resolve(), sha(mine))
    path, digest = explorer_file(
        "trailblaze.policy.explorers.examples.greedy_unknown:GreedyUnknown")
    assert path is not None and path.name == "greedy_unknown.py" and digest == sha(path)
    assert explorer_file("sga") == ((CHECKPOINT_DIR / "sga.pt").resolve(),
                                    sha(CHECKPOINT_DIR / "sga.pt"))
    model = tmp_path / "policy.onnx"
    model.write_bytes(b"not really a model, but a file with a digest")
    assert explorer_file("sga", str(model)) == (model.resolve(), sha(model))
    assert explorer_file("utility") == (None, None)
    # A RunSpec's identity carries it; the edited file no longer matches.
    from trailblaze.sim.batch.plan import plan

    (spec,) = plan([shipped_scenarios()["quick"]], [0], {"explorer.name": f"{mine}:Mine",
                                                          "explorer.checkpoint": None},
                   tmp_path / "out")
    assert spec.identity()["explorer_sha256"] == sha(mine)
    mine.write_text(GOOD_PLUGIN + "# edited\n")
    (again,) = plan([shipped_scenarios()["quick"]], [0], {"explorer.name": f"{mine}:Mine",
                                                           "explorer.checkpoint": None},
                    tmp_path / "out")
    assert again.identity() != spec.identity()


RAISING_PLUGIN = """\
class Mine:
    def reset(self, rng):
        pass

    def act(self, view):
        return helper(view.step)


def helper(step):
    raise ZeroDivisionError(f"no move at step {step}")
"""


def test_a_plugin_that_raises_shows_its_traceback_in_the_report(tmp_path: Path) -> None:
    plugin = tmp_path / "broken.py"
    plugin.write_text(RAISING_PLUGIN)
    p = _suite(tmp_path, "name: s\nruns:\n  - {scenario: quick, seeds: 0, locomotion: planar, "
               "max_decisions: 2}\ncriteria: {max_collisions_per_run: 0}\n")
    out = tmp_path / "out"
    assert main(["validate", f"{plugin}:Mine", "--suite", str(p), "--out", str(out),
                 "--workers", "1", "--no-progress"]) == 1
    md = (out / "report.md").read_text()
    head = md.split("## Criteria")[0]
    assert "max_error_runs" in head and "## Failing runs (1)" in head
    assert "Traceback:" in head and "in helper" in head and "ZeroDivisionError" in head
    assert "Of the runs judged: " in head
    assert "Traceback" in _check_html(out / "report.html")
