"""The file contracts (`trailblaze.contracts`) hold for real outputs; docs/DESIGN.md names them."""

from __future__ import annotations

import argparse
import ast
import io
import json
import re
import subprocess
import sys
import typing
from contextlib import redirect_stdout
from pathlib import Path

import pytest

from trailblaze import bench_contract as B
from trailblaze import contracts as C
from trailblaze.resources import SCENARIOS_DIR

ROOT = Path(__file__).resolve().parent.parent
DESIGN = ROOT / "docs" / "DESIGN.md"
QUICK = SCENARIOS_DIR / "quick.yaml"


def _keys(td: type) -> set[str]:
    """Every key of a contract and of the contracts nested in it."""
    out: set[str] = set()
    for k, tp in typing.get_type_hints(td).items():
        out.add(k)
        stack = [tp]
        while stack:
            t = stack.pop()
            if typing.is_typeddict(t):
                out |= _keys(t)
            stack += list(typing.get_args(t))
    return out


def test_contracts_import_nothing_heavy() -> None:
    code = ("import sys, trailblaze; before = set(sys.modules); import trailblaze.contracts; "
            "heavy = ('numpy', 'torch', 'mujoco', 'rerun', 'trailblaze.sim', 'trailblaze.policy');"
            " print(sorted(m for m in set(sys.modules) - before if m.split('.')[0] in heavy"
            " or m.startswith(heavy)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"
    tree = ast.parse((ROOT / "trailblaze" / "contracts.py").read_text(encoding="utf-8"))
    imported = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
                for a in n.names}
    imported |= {n.module.split(".")[0] for n in ast.walk(tree)
                 if isinstance(n, ast.ImportFrom) and n.module}
    assert imported <= {"__future__", "types", "typing"}


def test_checker_finds_what_breaks_a_contract() -> None:
    bad = {"scenario": "q", "seed": True, "status": "done", "coverage_at_decision": [0.1, "x"]}
    found = "\n".join(C.problems(bad, C.RunSummary))
    for needle in ("$.decisions: missing", "$.seed: expected int", "$.status: 'done'",
                   "$.coverage_at_decision[1]"):
        assert needle in found


def test_a_real_planar_run_gives_a_run_summary(quick_scenario) -> None:
    from trailblaze.sim.episode.runner import EXIT_CODES, STATUSES, run_scenario

    sc = quick_scenario("frontier", "planar", seed=2, decisions=3)
    summary = run_scenario(sc, scenario_path=QUICK, rrd_path=None,
                           handle_signals=False).summary
    summary = json.loads(json.dumps(summary))  # as written to the file
    assert C.RunSummary.__required_keys__ <= set(summary)
    assert C.problems(summary, C.RunSummary) == []
    assert summary["decisions"] == len(summary["coverage_at_decision"]) <= 3
    assert tuple(STATUSES) == C.STATUSES and EXIT_CODES == C.EXIT_CODES


def test_a_tiny_eval_gives_eval_metrics() -> None:
    from trailblaze.policy.evaluation.evaluate import (
        REPORT_STEPS,
        THRESHOLDS,
        EvalConfig,
        evaluate,
        metrics,
    )

    cfg = EvalConfig(explorer="frontier", episodes=2, steps=50, size=(15, 15), obstacles=3,
                     workers=1)
    m = json.loads(json.dumps(metrics(cfg, evaluate(cfg, progress=False))))
    assert C.EvalMetrics.__required_keys__ <= set(m)
    assert C.problems(m, C.EvalMetrics) == []
    assert tuple(map(str, THRESHOLDS)) == C.COVERAGE_LEVELS == tuple(m["steps_to_coverage"])
    assert tuple(map(str, REPORT_STEPS)) == C.REPORT_STEPS == tuple(m["coverage_at_step"])
    assert m["coverage_at_step"]["250"] is None  # past the 50-step budget


def test_bench_json_emits_the_bench_keys(monkeypatch: pytest.MonkeyPatch) -> None:
    """``trailblaze bench --json`` with its default parts, the slow measurements stubbed."""
    import torch

    from trailblaze.policy.evaluation import benchmarks as grid
    from trailblaze.sim.bench import locomotion, runs, world
    from trailblaze.sim.cli import bench

    monkeypatch.setattr(grid, "grid_env_steps_per_s", lambda *a, **k: 1.0)
    monkeypatch.setattr(grid, "random_moves_steps_per_s", lambda *a, **k: 1.0)
    monkeypatch.setattr(grid, "latency_ms", lambda *a, **k: {"median": 1.0, "p95": 1.0})
    monkeypatch.setattr(grid, "frontier_cap_rate", lambda *a, **k: {
        "frontier_cap": 256, "frontier_cap_hit_rate": 0.0, "frontiers_max": 1})
    monkeypatch.setattr(world, "_median_s", lambda *a, **k: 1e-3)
    moves = {"rtf": 1.0, "rtf_cpu": 1.0, "axial": 1.0, "diagonal": 1.0, "err_median": 0.0,
             "err_max": 0.0, "falls": 0.0, "timeouts": 0.0}
    monkeypatch.setattr(locomotion, "_random_moves", lambda *a, **k: dict(moves))
    monkeypatch.setattr(locomotion, "_physics_steps_per_s", lambda *a, **k: 1.0)
    monkeypatch.setattr(runs, "whole_run", lambda *a, **k: {"rtf": 1.0, "rtf_cpu": 1.0})
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    threads = torch.get_num_threads()
    out = io.StringIO()
    try:
        with redirect_stdout(out):
            assert bench.run(argparse.Namespace(json=True, only=None, quick=False)) == 0
    finally:
        torch.set_num_threads(threads)
    figures = json.loads(out.getvalue())
    assert set(B.BENCH_REQUIRED_KEYS) <= set(figures)
    assert set(figures) <= set(B.BenchFigures.__annotations__), "declare new figures"
    assert C.problems(figures, B.BenchFigures) == []


def test_the_train_part_keys_are_declared() -> None:
    from trailblaze.policy.evaluation import benchmarks as grid

    src = Path(grid.__file__).read_text(encoding="utf-8")
    setups = re.findall(r'\("(train_\w+)", dict\(', src)
    fn = ast.parse(src)
    res = next(n for n in ast.walk(fn)
               if isinstance(n, ast.FunctionDef) and n.name == "training_steps_per_s")
    ret = next(n for n in ast.walk(res) if isinstance(n, ast.Return))
    keys = [k.value for k in ret.value.keys]  # type: ignore[union-attr]
    assert setups and keys
    assert {f"{s}_{k}" for s in setups for k in keys} <= set(B.BenchFigures.__annotations__)


def test_design_md_names_every_contract_key() -> None:
    text = re.sub(r"```.*?```", "", DESIGN.read_text(encoding="utf-8"), flags=re.S)
    named = {w.strip('"') for code in re.findall(r"`([^`]+)`", text)
             for w in re.split(r"[\s{},:|/\[\]]+", code) if w}
    want = (_keys(C.RunSummary) | _keys(C.EvalMetrics) | set(B.BenchFigures.__annotations__)
            | set(C.STATUSES) | set(C.COVERAGE_LEVELS) | set(C.REPORT_STEPS) | _keys(C.StudyFile))
    assert sorted(want - named) == []
