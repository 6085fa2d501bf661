"""The robot-side planner (``trailblaze.deploy.Planner``) and the simulator agree: the maps of a
real physics run, handed to the planner as a ROS-style occupancy grid at each decision (with
the LiDAR hits the run's body checks used, and the robot's real trunk position as the pose),
give the moves the run made, proposed and filtered, at every decision."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from trailblaze.deploy import Planner, to_occupancy_grid
from trailblaze.sim.episode.build import load_explorer
from trailblaze.sim.episode.runner import build_setting, decide, finished, make_robot, start_episode
from trailblaze.sim.episode.summary import RunState


def physics_run(s) -> list[dict]:
    """Each decision of a planar run of ``s``: the map (ROS int8), the LiDAR hit points mapped
    so far, the trunk position, the robot's cell, a_pi and a_sigma."""
    arena, start, rng_explorer, rng_sensing = build_setting(s, sensing=True)
    explorer = load_explorer(s, "<test>", None)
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
    decisions = []
    while not finished(st):
        rec = {"grid": to_occupancy_grid(ep.map.state), "hits": np.concatenate(hits),
               "pose": robot.data.xpos[robot.trunk][:2].copy(), "cell": ep.cell}
        step = decide(st, robot, int(explorer.act(ep.view())))
        rec.update(a_pi=step.a_pi, a_sigma=step.a_sigma)
        decisions.append(rec)
        if step.ended:
            break
    return decisions


@pytest.mark.parametrize("explorer", ["utility", "sga"])
def test_planner_makes_the_runs_moves(explorer: str, quick_scenario: Callable[..., object]
                                      ) -> None:
    # Obstacles off the cell centres: the body checks (footprint, swept paths) decide moves.
    s = quick_scenario(explorer, "planar", 2, 30, arena__size_m=[12, 12],
                       limits__target_coverage=1.0, arena__obstacles__cylinders__count=10,
                       arena__obstacles__cylinders__snap_to_cells=False,
                       arena__obstacles__boxes__count=4,
                       arena__obstacles__boxes__snap_to_cells=False)
    run = physics_run(s)
    assert len(run) == 30
    rng = np.random.SeedSequence(s.seed).spawn(4)[2]  # the run's explorer stream
    planner = Planner.from_scenario(s)
    planner.reset(rng=np.random.default_rng(rng))
    blind = Planner.from_scenario(s, footprint_m=(0.0, 0.0))  # the grid-only filter
    blind.reset(rng=np.random.default_rng(rng))
    res, origin = s.arena.cell_size_m, (0.0, 0.0)
    differs = 0
    for k, d in enumerate(run):
        pose = tuple(d["pose"])
        wp = planner.plan(d["grid"], res, origin, pose, obstacles_xy_m=d["hits"])
        assert wp.from_cell == d["cell"], k
        assert (wp.proposed, wp.move) == (d["a_pi"], d["a_sigma"]), k
        differs += blind.plan(d["grid"], res, origin, pose).proposed != d["a_pi"]
    assert planner.step == len(run)
    assert len({d["a_sigma"] for d in run}) >= 3  # a real walk, not one move repeated
    assert differs  # the body checks mattered: without them the moves differ
