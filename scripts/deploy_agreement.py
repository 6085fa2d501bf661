"""How often the robot-side planner makes the simulator's move (docs/DEPLOY.md).

Planar runs of a cluttered 12 x 12 m arena (10 cylinders and 4 boxes off the cell centres),
30 decisions each; at every decision the run's map goes to ``trailblaze.deploy.Planner`` as a
ROS grid with the robot's trunk position, in three forms: with the LiDAR hits the run mapped
(``hits``), with the planner's default obstacle points from the grid's occupied cells
(``cells``), and without body checks (``grid-only``). Prints, per explorer, the decisions
where proposed and filtered move equal the run's, and the first decision that differs.

    python -m scripts.deploy_agreement --seeds 10:20 --explorers utility,sga
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from trailblaze.deploy import Planner, to_occupancy_grid
from trailblaze.resources import SCENARIOS_DIR
from trailblaze.sim.episode.build import load_explorer
from trailblaze.sim.episode.runner import build_setting, decide, finished, make_robot, start_episode
from trailblaze.sim.episode.streams import RunStreams
from trailblaze.sim.episode.summary import RunState
from trailblaze.sim.scenario.loading import load_scenario, override

CLUTTER = {"locomotion": "planar", "limits.max_decisions": 30, "arena.size_m": [12, 12],
           "limits.target_coverage": 1.0, "arena.obstacles.cylinders.count": 10,
           "arena.obstacles.cylinders.snap_to_cells": False, "arena.obstacles.boxes.count": 4,
           "arena.obstacles.boxes.snap_to_cells": False}


def capture(s) -> list[dict]:
    """Each decision of a planar run of ``s``: the map (ROS int8), the LiDAR hit points mapped
    so far, the trunk position, the robot's cell and the moves (a_pi, a_sigma)."""
    arena, start, rng_explorer, rng_sensing = build_setting(s, sensing=True)
    explorer = load_explorer(s, "<script>", None)
    explorer.reset(rng_explorer)
    st = RunState(s, arena, start)
    robot = make_robot(st, explorer, None, rng_sensing)
    hits: list[np.ndarray] = []
    scan = robot.lidar.scan

    def tapped(data):  # every scan the map integrates, the corner scans of diagonals too
        out = scan(data)
        hits.append(out.points()[out.hits])
        return out

    robot.lidar.scan = tapped
    ep = start_episode(st, robot)
    out = []
    while not finished(st):
        d = {"grid": to_occupancy_grid(ep.map.state), "hits": np.concatenate(hits),
             "pose": tuple(robot.data.xpos[robot.trunk][:2]), "cell": ep.cell}
        step = decide(st, robot, int(explorer.act(ep.view())))
        d["moves"] = (step.a_pi, step.a_sigma)
        out.append(d)
        if step.ended:
            break
    return out


def agreement(s, run: list[dict], mode: str) -> tuple[int, int | None]:
    kw = {"footprint_m": (0.0, 0.0)} if mode == "grid-only" else {}
    p = Planner.from_scenario(s, **kw)
    p.reset(rng=RunStreams(s.seed).get("explorer"))
    same, first = 0, None
    for k, d in enumerate(run):
        wp = p.plan(d["grid"], s.arena.cell_size_m, (0.0, 0.0), d["pose"],
                    obstacles_xy_m=d["hits"] if mode == "hits" else None)
        ok = (wp.proposed, wp.move) == d["moves"]
        same += ok
        if not ok and first is None:
            first = k + 1
    return same, first


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="10:20")
    ap.add_argument("--explorers", default="utility,sga")
    args = ap.parse_args()
    a, b = (int(v) for v in args.seeds.split(":"))
    base = load_scenario(SCENARIOS_DIR / "quick.yaml")
    table = {}
    for name in args.explorers.split(","):
        rows = {m: {"same": 0, "decisions": 0, "runs_all_same": 0, "first_differs": []}
                for m in ("hits", "cells", "grid-only")}
        for seed in range(a, b):
            s = override(base, {**CLUTTER, "explorer.name": name, "seed": seed})
            run = capture(s)
            for m, r in rows.items():
                same, first = agreement(s, run, m)
                r["same"] += same
                r["decisions"] += len(run)
                r["runs_all_same"] += first is None
                r["first_differs"].append(first)
        table[name] = rows
        print(json.dumps({name: rows}), flush=True)


if __name__ == "__main__":
    main()
