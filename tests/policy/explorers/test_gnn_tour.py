"""The shipped ``gnn-tour`` policy (GATv2 cloned from the ``tour`` planner by DAgger): it loads
by name, decides, runs under ``trailblaze eval`` and takes the tour planner's moves on a
training world."""

from __future__ import annotations

import json

import numpy as np

from trailblaze.policy.explorers.gnn import load_gnn_explorer, shipped_checkpoint
from trailblaze.policy.explorers.registry import LEARNED, make_explorer
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.sim.cli import main

AGREE = 36
"""Of 80 states: the shipped clone agreed on 51, 50 and 44 on training worlds 0, 1 and 2."""


def test_it_is_a_shipped_learned_name_with_its_teacher_in_the_metadata() -> None:
    assert "gnn-tour" in LEARNED
    path = shipped_checkpoint("gnn-tour")
    assert path.is_file() and path.stat().st_size < 1_000_000
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["observation"] == "trailblaze-v2"
    assert meta["train"]["teacher"].startswith("tour")


def test_greedy_moves_are_the_tour_planner_s_along_its_own_path() -> None:
    """On training world 0 (never a held-out one) the clone's likeliest move is the tour
    planner's in about half the states of the planner's own first 80 moves (51 of 80 when
    shipped; one move in nine by chance)."""
    env = GridExploreEnv(observation="trailblaze-v2", terminate_on_coverage=False)
    env.reset(seed=0)
    tour, clone = make_explorer("tour"), load_gnn_explorer("gnn-tour", greedy=True)
    tour.reset(np.random.default_rng(0))
    same = 0
    for _ in range(80):
        view = env.view()
        a = tour.act(view)
        same += clone.act(view) == a
        env.step(a)
    assert same >= AGREE


def test_trailblaze_eval_runs_it(tmp_path) -> None:
    rc = main(["eval", "--explorer", "gnn-tour", "--episodes", "1", "--steps", "30",
               "--size", "20", "20", "--obstacles", "4", "--seed", "7", "--workers", "1",
               "--quiet", "--out", str(tmp_path)])
    assert rc == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["explorer"] == "gnn-tour" and m["episodes"] == 1
