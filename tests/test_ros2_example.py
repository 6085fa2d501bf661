"""``examples/ros2_planner_node.py`` without ROS: its logic (``WaypointBridge``) fed
OccupancyGrid- and pose-shaped messages plans a waypoint when one is due, waits while the
robot walks, plans the next on arrival, and refuses a rotated map."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path
from types import SimpleNamespace as NS

import numpy as np
import pytest

from trailblaze.deploy import Planner

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "ros2_planner_node.py"


def _example():
    spec = importlib.util.spec_from_file_location("ros2_planner_node_example", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def grid_msg(yaw: float = 0.0) -> NS:
    """An OccupancyGrid: 8 x 8 m at 0.25 m, origin (-2, -1), known free inside [-1, 5) x
    [0, 6), unknown around it, in frame "map"."""
    res, h, w = 0.25, 32, 32
    g = np.full((h, w), -1, dtype=np.int8)
    g[4:28, 4:28] = 0
    q = NS(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
    info = NS(resolution=res, width=w, height=h,
              origin=NS(position=NS(x=-2.0, y=-1.0, z=0.0), orientation=q))
    return NS(header=NS(frame_id="map"), info=info, data=g.ravel().tolist())


def test_bridge_plans_when_due() -> None:
    mod = _example()
    assert "rclpy" not in sys.modules  # loading the example imports no ROS
    bridge = mod.WaypointBridge(Planner("utility", footprint_m=(0.3, 0.2)), 0.25)
    assert bridge.on_pose(1.5, 2.5) is None  # no map yet
    goal = bridge.on_map(grid_msg())
    assert goal is not None and goal.frame_id == "map" and goal.waypoint.move != 4
    assert max(abs(goal.x - 1.5), abs(goal.y - 2.5)) == pytest.approx(1.0)
    assert goal.yaw == pytest.approx(math.atan2(goal.y - 2.5, goal.x - 1.5))
    assert bridge.on_pose(1.6, 2.5) is None  # walking: nothing new
    assert bridge.on_map(grid_msg()) is None
    nxt = bridge.on_pose(goal.x + 0.1, goal.y)  # arrived (within 0.25 m)
    assert nxt is not None and nxt is not goal and bridge.planner.step == 2
    # A scan's hits become the body checks' obstacle points: a return 0.3 m east of the robot
    # blocks the moves whose swept footprint holds it.
    bridge.on_pose(1.5, 2.5)
    scan = NS(ranges=[0.3, float("inf"), float("nan"), 0.01], angle_min=0.0,
              angle_increment=math.pi / 2, range_min=0.05, range_max=8.0)
    bridge.on_scan(scan)
    np.testing.assert_allclose(bridge.obstacles(), [[1.8, 2.5]])
    bridge.goal = None
    east = bridge.update().waypoint
    assert east.move != 5 and not bridge.planner.context.feasible[5]
    with pytest.raises(ValueError, match="rotated"):
        mod.grid_of(grid_msg(yaw=0.5))
