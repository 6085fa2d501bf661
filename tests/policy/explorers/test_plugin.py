"""Plugin explorers: both spec forms load, every load failure is one line, moves are checked,
and the view's public fields are the ones docs/PLUGINS.md documents."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from trailblaze.policy.evaluation.evaluate import EvalConfig, run_episodes
from trailblaze.policy.explorers.base import AgentView
from trailblaze.policy.explorers.plugin import (
    PluginExplorer,
    PluginLoadError,
    PluginRunError,
    check_move,
    is_plugin_spec,
    load_plugin,
    resolve_spec,
)
from trailblaze.policy.explorers.registry import make_explorer
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.mapping.worlds import WorldConfig

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = "trailblaze.policy.explorers.examples.greedy_unknown:GreedyUnknown"
EXAMPLE_FILE = "policy/explorers/examples/greedy_unknown.py:GreedyUnknown"
SMALL = dict(episodes=2, steps=100, size=(20, 20), obstacles=5, workers=1)

PLUGIN = '''
import numpy as np
from trailblaze.policy.explorers.base import Explorer

LIMIT = 3


class Mine:
    def reset(self, rng):
        self.rng = rng

    def act(self, view):
        ok = np.flatnonzero(view.feasible)
        return ok[self.rng.integers(len(ok))]  # a numpy integer: allowed


class Sub(Explorer):
    def act(self, view):
        return 4


def factory():
    return Mine()


class Broken:
    def __init__(self):
        raise RuntimeError("no GPU here")


class NoAct:
    def reset(self, rng):
        pass


class Returns(Mine):
    value = None

    def act(self, view):
        return type(self).value


class Raises(Mine):
    def act(self, view):
        if view.step == 2:
            raise KeyError("lost")
        return super().act(view)
'''


@pytest.fixture
def plugin_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "my_policy.py").write_text(PLUGIN)
    (tmp_path / "syntax.py").write_text("def (:\n")
    (tmp_path / "boom.py").write_text("raise ImportError('needs cuda')\n")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _view(steps: int = 3) -> tuple[AgentView, GridExploreEnv]:
    env = GridExploreEnv(world=WorldConfig(rows=16, cols=12, circles=4))
    env.reset(seed=5)
    for _ in range(steps):
        env.step(int(np.flatnonzero(env.view().feasible)[-1]))
    return env.view(), env


def test_spec_forms() -> None:
    assert is_plugin_spec("pkg.mod:Attr") and is_plugin_spec("a/b.py:f") and is_plugin_spec("x:y")
    for name in ("sga", "frontier", "runs/a.pt", "runs/a:b.pt", ":X", "mod:", "mod:1x", "m:a.b"):
        assert not is_plugin_spec(name), name


@pytest.mark.parametrize("spec", ["my_policy.py:Mine", "my_policy.py:factory",
                                  "my_policy.py:Sub"])
def test_a_file_plugin_loads_from_the_current_folder(spec: str, plugin_dir: Path) -> None:
    ex = make_explorer(spec)
    assert isinstance(ex, PluginExplorer) and ex.name == spec
    ex.reset(np.random.default_rng(0))
    view, _ = _view()
    a = ex.act(view)
    assert type(a) is int and view.feasible[a]
    absolute = resolve_spec(spec)
    assert absolute == f"{plugin_dir / spec.split(':')[0]}:{spec.split(':')[1]}"
    assert make_explorer(absolute).impl.__class__.__module__ == ex.impl.__class__.__module__


def test_a_relative_file_is_taken_from_the_base_folder_first(plugin_dir: Path,
                                                             tmp_path_factory) -> None:
    elsewhere = tmp_path_factory.mktemp("cwd")
    assert resolve_spec("my_policy.py:Mine", base=plugin_dir).startswith(str(plugin_dir))
    assert resolve_spec("nope.py:Mine", base=plugin_dir) == f"{plugin_dir}/nope.py:Mine"
    assert resolve_spec("pkg.mod:X", base=elsewhere) == "pkg.mod:X"


def test_the_shipped_example_loads_both_ways(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    for spec in (EXAMPLE, EXAMPLE_FILE):
        ex = make_explorer(spec)
        assert ex.name == spec and type(ex.impl).__name__ == "GreedyUnknown"


@pytest.mark.parametrize(("spec", "needle"), [
    ("nosuch.mod:X", "no module named 'nosuch' (install it, or put its folder on PYTHONPATH"),
    ("trailblaze.policy.nosuch:X", "no module named 'trailblaze.policy.nosuch'"),
    ("missing.py:X", "no such file '{d}/missing.py'"),
    ("my_policy.py:Nope", "'my_policy.py' has no attribute 'Nope'"),
    ("trailblaze.policy:Nope", "'trailblaze.policy' has no attribute 'Nope'"),
    ("my_policy.py:LIMIT", "'LIMIT' is not callable (of type int)"),
    ("my_policy.py:Broken", "calling Broken() raised RuntimeError: no GPU here"),
    ("my_policy.py:NoAct", "NoAct() returned a NoAct without a callable act; an explorer needs"),
    ("my_policy.py:np", "'np' is not callable (of type module)"),
    ("syntax.py:X", "running syntax.py raised SyntaxError"),
    ("boom.py:X", "running boom.py raised ImportError: needs cuda"),
])
def test_load_failures_are_one_line_naming_the_spec(spec: str, needle: str,
                                                    plugin_dir: Path) -> None:
    with pytest.raises(PluginLoadError) as e:
        load_plugin(resolve_spec(spec))
    msg = str(e.value)
    assert "\n" not in msg and needle.format(d=plugin_dir) in msg, msg
    assert msg.startswith(f"plugin '{resolve_spec(spec)}': ")


@pytest.mark.parametrize("value", [0, 8, np.int64(3), np.uint8(2), np.array(5)])
def test_integer_moves_pass(value) -> None:
    assert check_move(value, "x:y", 0) == int(value)


@pytest.mark.parametrize("value", [9, -1, 2.5, 2.0, np.float64(3.0), None, True, np.bool_(False),
                                   "3", [1], np.array([1, 2])])
def test_anything_else_is_refused(value) -> None:
    with pytest.raises(PluginRunError, match=r"^explorer 'x:y': act returned .* at decision 7, "
                       r"not a move index \(an int in 0..8"):
        check_move(value, "x:y", 7)


def test_a_raising_plugin_keeps_its_traceback(plugin_dir: Path) -> None:
    ex = make_explorer("my_policy.py:Raises")
    ex.reset(np.random.default_rng(1))
    env = GridExploreEnv(world=WorldConfig(rows=16, cols=12, circles=4))
    env.reset(seed=5)
    with pytest.raises(PluginRunError) as e:
        for _ in range(5):
            env.step(ex.act(env.view()))
    assert str(e.value) == ("explorer 'my_policy.py:Raises': act raised KeyError: 'lost' at "
                            "decision 2")
    assert "my_policy.py" in e.value.detail and 'raise KeyError("lost")' in e.value.detail
    import pickle

    back = pickle.loads(pickle.dumps(e.value))  # from an eval worker to the parent
    assert str(back) == str(e.value) and back.detail == e.value.detail


@pytest.mark.parametrize("value", [9, 2.5, None])
def test_a_bad_move_in_eval_names_the_explorer(value, plugin_dir: Path) -> None:
    spec = resolve_spec("my_policy.py:Returns")
    returns = type(make_explorer(spec).impl)  # the file is loaded once: one class for all
    returns.value = value
    with pytest.raises(PluginRunError) as e:
        run_episodes(EvalConfig(explorer=spec, **SMALL), [7, 8])
    assert str(e.value) == (f"explorer {spec!r}: act returned {value!r} "
                            f"({type(value).__name__}) at decision 0, not a move index (an "
                            "int in 0..8; docs/PLUGINS.md)")


def test_the_example_explores_the_grid_world_reproducibly(monkeypatch) -> None:
    monkeypatch.chdir(ROOT)
    cfg = EvalConfig(explorer=EXAMPLE_FILE, **SMALL)
    a, b = (run_episodes(cfg, [7, 8]) for _ in range(2))
    for ra, rb in zip(a, b, strict=True):
        assert np.array_equal(ra.coverage, rb.coverage)
        assert ra.coverage[-1] > ra.coverage[0] and ra.coverage[-1] > 0.8, ra.coverage[-1]


# ---- the view: docs/PLUGINS.md's fields, shapes and dtypes, on a real episode's view

def _doc_fields() -> list[tuple[str, str, str]]:
    doc = (ROOT / "docs" / "PLUGINS.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| `view\.(\w+)` \| ([^|]+?) \| ([^|]+?) \|", doc, re.M)
    assert len(rows) >= 7, rows
    named = set(re.findall(r"\bview\.(\w+)", doc))
    assert named <= {r[0] for r in rows}, "the doc uses view fields its table does not list"
    return rows


@pytest.mark.parametrize(("name", "shape", "dtype"), _doc_fields())
def test_every_documented_view_field(name: str, shape: str, dtype: str) -> None:
    view, env = _view()
    rows, cols = env.map.grid.shape
    want = eval(shape, {"rows": rows, "cols": cols})  # "(rows, cols)", "(9,)", "()"
    value = getattr(view, name)
    if isinstance(value, np.ndarray):
        assert value.shape == want and value.dtype == np.dtype(dtype)
        assert not value.flags.writeable
        with pytest.raises(ValueError):
            value.flat[0] = value.flat[0]
    elif isinstance(value, tuple):
        assert len(value) == want[0] and all(type(v) is int for v in value) and dtype == "int"
    else:
        assert want == () and type(value) is int and dtype == "int"


def test_the_view_is_the_navigation_map_and_cannot_change_it() -> None:
    view, env = _view(steps=6)
    ctx = view.context
    assert np.array_equal(view.state, env.map.nav_state()) and view.state.dtype == np.int8
    assert np.array_equal(view.frontier, ctx.frontier)
    assert np.array_equal(view.feasible, ctx.feasible)
    assert view.step == 6 and view.visits[view.cell] >= 1
    assert [tuple(m) for m in view.moves] == [(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1)]
    assert env.map.state.flags.writeable  # the harness's own arrays stay writeable
    assert env._episode.visits.flags.writeable
