"""Behaviour pinned across refactors: summaries, eval metrics and grid observations recorded
on main 7b07189 (before the package move, ``tests/data/pinned.json``) must come out the same."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from trailblaze.policy.evaluation.evaluate import EvalConfig, evaluate, metrics
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.resources import SCENARIOS_DIR
from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.scenario.loading import load_scenario, override

PINNED = json.loads((Path(__file__).parent / "data" / "pinned.json").read_text())
QUICK = SCENARIOS_DIR / "quick.yaml"


@pytest.mark.parametrize("case", PINNED["runs"], ids=lambda c: f"{c['explorer']}-{c['locomotion']}")
def test_run_summary_unchanged(case: dict) -> None:
    s = override(load_scenario(QUICK), {
        "explorer.name": case["explorer"], "locomotion": case["locomotion"],
        "seed": case["seed"], "limits.max_decisions": case["max_decisions"]})
    got = run_scenario(s, scenario_path=QUICK, handle_signals=False).summary
    assert {k: got[k] for k in case["summary"]} == case["summary"]


@pytest.mark.parametrize("case", PINNED["eval"], ids=lambda c: c["explorer"])
def test_eval_metrics_unchanged(case: dict) -> None:
    cfg = EvalConfig(explorer=case["explorer"], episodes=case["episodes"], steps=case["steps"],
                     size=tuple(case["size"]), obstacles=case["obstacles"], seed=case["seed"],
                     workers=1)
    got = json.loads(json.dumps(metrics(cfg, evaluate(cfg, progress=False))))
    timing = {"wall_s_per_episode", "wall_s"}
    assert {k: got[k] for k in case["metrics"] if k not in timing} == {
        k: v for k, v in case["metrics"].items() if k not in timing}


@pytest.mark.parametrize("case", PINNED["grid_obs"], ids=lambda c: c["observation"])
def test_grid_observations_unchanged(case: dict) -> None:
    env = GridExploreEnv(observation=case["observation"], reward=case["reward"])
    obs, _ = env.reset(seed=case["seed"])
    h = hashlib.sha256()
    rewards = []
    rng = np.random.default_rng(case["action_seed"])
    for _ in range(case["steps"]):
        for k in sorted(obs):
            h.update(np.ascontiguousarray(obs[k]).tobytes())
        obs, r, *_ = env.step(int(rng.integers(9)))
        rewards.append(r)
    assert h.hexdigest() == case["sha256"]
    assert rewards == case["rewards"]
