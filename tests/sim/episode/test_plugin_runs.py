"""Plugin explorers end to end, as a user names them: the shipped example and a plugin written
from docs/PLUGINS.md alone, in eval, run, sweep and a scenario file; bad plugins are one line
and exit 2; a plugin failing mid-run is status error with its traceback, recording readable."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from trailblaze.sim.cli import main

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = "trailblaze.policy.explorers.examples.greedy_unknown:GreedyUnknown"
EVAL = ["--episodes", "2", "--steps", "100", "--size", "20", "20", "--obstacles", "5",
        "--workers", "1"]
RUN = ["--locomotion", "planar", "--max-decisions", "8", "--no-progress"]
BAD = '''
import numpy as np
from my_policy import MyPolicy  # noqa: F401  (unused: the file loads on its own)
'''
EXTRA = '''

class Nine(MyPolicy):
    def act(self, view):
        return 9


class Raises(MyPolicy):
    def act(self, view):
        if view.step == 2:
            return {}["no such key"]
        return super().act(view)


class Checks(MyPolicy):
    """Fails the run unless the view is the navigation map, read-only."""

    def act(self, view):
        assert np.array_equal(view.state, view.map.nav_state())
        assert not view.state.flags.writeable and not view.visits.flags.writeable
        assert all(type(v) is int for v in view.cell) and view.feasible.shape == (9,)
        if (view.state != view.map.state).any():
            np.save(__file__ + ".blocked.npy", np.array([1]))
        return super().act(view)


class Broken:
    def __init__(self):
        raise RuntimeError("no GPU here")
'''


def _doc_plugin() -> str:
    """The minimal plugin of docs/PLUGINS.md, exactly as the page shows it."""
    doc = (ROOT / "docs" / "PLUGINS.md").read_text(encoding="utf-8")
    code = re.search(r"A minimal plugin, `my_policy.py`:\n\n```python\n(.*?)```", doc, re.S)
    assert code is not None
    return code.group(1)


@pytest.fixture
def user(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A user's folder holding my_policy.py (from the docs) and more plugins; the cwd."""
    (tmp_path / "my_policy.py").write_text(_doc_plugin() + EXTRA)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_eval_runs_the_example_and_the_users_plugin(user: Path) -> None:
    names = f"{EXAMPLE},my_policy.py:MyPolicy"
    assert main(["eval", "--explorer", names, *EVAL, "--out", "ev"]) == 0
    comp = json.loads((user / "ev" / "comparison.json").read_text())
    assert list(comp) == [EXAMPLE, f"{user}/my_policy.py:MyPolicy"]
    assert (user / "ev" / "my_policy-MyPolicy" / "metrics.json").is_file()
    assert (user / "ev" / "trailblaze.policy.explorers.examples.greedy_unknown-GreedyUnknown"
            / "metrics.json").is_file()
    for m in comp.values():
        assert m["episodes"] == 2 and m["final_coverage_median"] > 0.5


@pytest.mark.parametrize("spec", [EXAMPLE, "my_policy.py:MyPolicy",
                                  str(ROOT / "policy/explorers/examples/greedy_unknown.py")
                                  + ":GreedyUnknown"])
def test_run_with_a_plugin(spec: str, user: Path) -> None:
    assert main(["run", "quick", "--explorer", spec, *RUN, "--rrd", "r.rrd"]) == 0
    s = json.loads((user / "r.summary.json").read_text())
    want = f"{user}/{spec}" if spec.startswith("my_policy") else spec  # a file: absolute
    assert s["explorer"] == want and s["checkpoint"] is None
    assert s["status"] in ("target_reached", "budget_spent") and s["decisions"] >= 1
    assert "traceback" not in s


def test_sweep_with_a_plugin(user: Path) -> None:
    assert main(["sweep", "quick", "--seeds", "0:2", "--explorer", "my_policy.py:MyPolicy",
                 *RUN, "--out", "sw"]) == 0
    rows = (user / "sw" / "results.csv").read_text().splitlines()[1:]
    assert len(rows) == 2 and all(",budget_spent," in r or ",target_reached," in r for r in rows)
    one = json.loads((user / "sw" / "runs" / "quick" / "0.json").read_text())
    assert one["explorer"] == f"{user}/my_policy.py:MyPolicy"


def test_a_scenario_names_a_plugin_relative_to_its_file(user: Path, tmp_path_factory,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    scen = user / "s.yaml"
    scen.write_text("name: plug\narena: {size_m: [8, 8], obstacles: {cylinders: {count: 6}}}\n"
                    "explorer: {name: my_policy.py:Checks}\nlocomotion: planar\n"
                    "limits: {max_decisions: 12}\n")
    monkeypatch.chdir(tmp_path_factory.mktemp("elsewhere"))
    assert main(["run", str(scen), "--rrd", "r.rrd", "--no-progress"]) == 0
    s = json.loads(Path("r.summary.json").read_text())
    assert s["explorer"] == "my_policy.py:Checks" and s["status"] != "error", s.get("traceback")
    # The robot's map has body clearance: navigation saw blocked free cells as occupied.
    assert (user / "my_policy.py.blocked.npy").is_file()


@pytest.mark.parametrize(("args", "needles"), [
    (["run", "quick", "--explorer", "nosuch.mod:X"],
     ["run: error: --explorer: plugin 'nosuch.mod:X': no module named 'nosuch'"]),
    (["run", "quick", "--explorer", "gone.py:X"],
     ["--explorer: plugin '{d}/gone.py:X': no such file '{d}/gone.py'"]),
    (["run", "quick", "--explorer", "my_policy.py:Nope"],
     ["--explorer: plugin '{d}/my_policy.py:Nope': 'my_policy.py' has no attribute 'Nope'"]),
    (["run", "quick", "--explorer", "my_policy.py:np"], ["'np' is not callable"]),
    (["run", "quick", "--explorer", "my_policy.py:Broken"],
     ["calling Broken() raised RuntimeError: no GPU here"]),
    (["run", "quick", "--explorer", "trailblaze.policy.explorers.base:AgentView"],
     ["calling AgentView() raised TypeError"]),
    (["run", "quick", "--explorer", "bad.py:X"],
     ["plugin '{d}/bad.py:X': running bad.py raised ModuleNotFoundError: No module named "
      "'my_policy'"]),
    (["run", "quick", "--explorer", "oracle:"], ["--explorer: unknown explorer 'oracle:'",
                                                 "or a plugin 'package.module:attr' or "
                                                 "'path/to/file.py:attr'"]),
    (["run", "quick", "--explorer", "trailblaze.policy.mapping.actions:action_index"],
     ["calling action_index() raised TypeError"]),
    (["sweep", "quick", "--seeds", "0:2", "--explorer", "my_policy.py:Nope"],
     ["sweep: error: --explorer: plugin '{d}/my_policy.py:Nope'"]),
    (["eval", "--explorer", "frontier,my_policy.py:Broken"],
     ["eval: error: --explorer: plugin '{d}/my_policy.py:Broken': calling Broken() raised"]),
    (["eval", "--explorer", "nosuch:X"], ["eval: error: --explorer: plugin 'nosuch:X': no module"]),
])
def test_a_plugin_that_cannot_load_is_one_line_and_exit_2(one_line,
        args: list[str], needles: list[str], user: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    (user / "bad.py").write_text(BAD)
    assert main(args) == 2
    one_line(*(n.format(d=user) for n in needles))
    assert not (user / "runs").exists()


def test_a_scenario_field_names_the_file_and_field(one_line, user: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    scen = user / "s.yaml"
    for name, needle in [("my_policy.py:NoSuch", "'my_policy.py' has no attribute 'NoSuch'"),
                         ("oracle", "must be one of sga, sga-paper, gnn-tour, frontier, utility, "
                          "mmpf, random, tour, or a plugin 'package.module:attr' or "
                          "'path/to/file.py:attr', got 'oracle'")]:
        scen.write_text(f"name: plug\nexplorer: {{name: '{name}'}}\n")
        for cmd in (["run", str(scen)], ["sweep", str(scen), "--seeds", "0:1"]):
            assert main(cmd) == 2
            one_line(f"{scen}: explorer.name: ", needle)
    assert not (user / "runs").exists()


@pytest.mark.parametrize(("attr", "reason"), [
    ("Nine", "act returned 9 (int) at decision 0, not a move index (an int in 0..8"),
    ("Raises", "act raised KeyError: 'no such key' at decision 2"),
])
def test_a_failing_plugin_ends_the_run_with_status_error(attr: str, reason: str, user: Path,
                                                         capsys) -> None:
    assert main(["run", "quick", "--explorer", f"my_policy.py:{attr}", *RUN,
                 "--rrd", "r.rrd"]) == 1
    s = json.loads((user / "r.summary.json").read_text())
    assert s["status"] == "error" and reason in s["reason"] and "\n" not in s["reason"]
    assert s["traceback"].startswith("Traceback (most recent call last)")
    if attr == "Raises":  # the user's own frame is in it
        assert f'File "{user}/my_policy.py"' in s["traceback"]
        assert s["decisions"] == 2 and len(s["coverage_at_decision"]) == 2
    capsys.readouterr()
    assert main(["inspect", "r.rrd", "--json"]) == 0  # the recording is whole and readable
    back = json.loads(capsys.readouterr().out)
    assert back["status"] == "error" and back["traceback"] == s["traceback"]


def test_a_failing_plugin_in_a_sweep_is_an_error_row(user: Path) -> None:
    assert main(["sweep", "quick", "--seeds", "0:2", "--explorer", "my_policy.py:Raises",
                 *RUN, "--out", "sw", "--recordings"]) == 1
    for seed in (0, 1):
        r = json.loads((user / "sw" / "runs" / "quick" / f"{seed}.json").read_text())
        assert r["status"] == "error" and "KeyError" in r["error"] and "traceback" in r
        assert (user / "sw" / "recordings" / "quick" / f"{seed}.rrd").stat().st_size > 0


@pytest.mark.parametrize(("attr", "needle"), [
    ("Nine", "act returned 9 (int) at decision 0, not a move index"),
    ("Raises", "act raised KeyError: 'no such key' at decision 2"),
])
@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_failing_plugin_in_eval_is_one_line_naming_it(one_line, attr: str, needle: str,
                                                        workers: str, user: Path,
                                                        capsys) -> None:
    args = [*EVAL[:-1], workers] if workers == "1" else [  # two chunks: the worker pool
        "--episodes", "5", *EVAL[2:-1], workers]
    assert main(["eval", "--explorer", f"my_policy.py:{attr}", *args, "--out", "ev"]) == 1
    one_line(f"trailblaze eval: error: explorer '{user}/my_policy.py:{attr}': {needle}")
    assert not (user / "ev" / "metrics.json").exists()
