"""The robot-side planner (``trailblaze.deploy.Planner``) and the simulator agree: the maps of a
real physics run, handed to the planner as a ROS-style occupancy grid at each decision (with
the LiDAR hits the run's body checks used, and the robot's real trunk position as the pose),
give the moves the run made, proposed and filtered, at every decision."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from scripts.deploy_agreement import capture
from trailblaze.deploy import Planner
from trailblaze.sim.episode.streams import RunStreams


@pytest.mark.parametrize("explorer", ["tour", "utility", "sga"])
def test_planner_makes_the_runs_moves(explorer: str, quick_scenario: Callable[..., object]
                                      ) -> None:
    # Obstacles off the cell centres: the body checks (footprint, swept paths) decide moves.
    s = quick_scenario(explorer, "planar", 2, 30, arena__size_m=[12, 12],
                       limits__target_coverage=1.0, arena__obstacles__cylinders__count=10,
                       arena__obstacles__cylinders__snap_to_cells=False,
                       arena__obstacles__boxes__count=4,
                       arena__obstacles__boxes__snap_to_cells=False)
    run = capture(s)  # the run's decisions, as scripts/deploy_agreement.py measures them
    assert len(run) == 30
    streams = RunStreams(s.seed)  # the planners draw the run's explorer stream
    planner = Planner.from_scenario(s)
    planner.reset(rng=streams.get("explorer"))
    blind = Planner.from_scenario(s, footprint_m=(0.0, 0.0))  # the grid-only filter
    blind.reset(rng=streams.get("explorer"))
    res, origin = s.arena.cell_size_m, (0.0, 0.0)
    differs = 0
    for k, d in enumerate(run):
        pose = d["pose"]
        wp = planner.plan(d["grid"], res, origin, pose, obstacles_xy_m=d["hits"])
        assert wp.from_cell == d["cell"], k
        assert (wp.proposed, wp.move) == d["moves"], k
        differs += blind.plan(d["grid"], res, origin, pose).proposed != d["moves"][0]
    assert planner.step == len(run)
    assert len({d["moves"][1] for d in run}) >= 3  # a real walk, not one move repeated
    assert differs  # the body checks mattered: without them the moves differ
