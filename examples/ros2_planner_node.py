"""An example ROS 2 node: the validated explorer on a real robot, through ``trailblaze.deploy``.

Subscribes to ``/map`` (``nav_msgs/msg/OccupancyGrid``), the robot's pose (``/odom``,
``nav_msgs/msg/Odometry``; the pose must be in the map's frame: remap to a localized pose
topic, or run it where odom and map coincide) and ``/scan`` (``sensor_msgs/msg/LaserScan``,
taken at the pose's frame: its hit points, kept in the map frame to 1 cm, are the obstacle
points of the body checks, as the harness uses its LiDAR's), and publishes the next waypoint on
``/next_waypoint`` (``geometry_msgs/msg/PoseStamped``, in the map's frame) for the robot's
own navigation stack to reach. A new waypoint is planned when the robot is within
``arrive_tolerance_m`` of the last one (or none was planned yet); a null move (boxed in) is
published as the robot's own position, so the robot stays.

Not part of the package (nothing imports it): the ROS side is only ``main``; the logic,
``WaypointBridge``, takes plain message-shaped objects and is tested without ROS
(``tests/test_ros2_example.py``).

    python examples/ros2_planner_node.py --ros-args -p explorer:=sga.onnx -p cell_m:=1.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from trailblaze.deploy import Planner, Waypoint


@dataclass
class Goal:
    """What the node publishes: a PoseStamped's frame, position and yaw (facing the move)."""

    frame_id: str
    x: float
    y: float
    yaw: float
    waypoint: Waypoint


def grid_of(msg: Any) -> tuple[np.ndarray, float, tuple[float, float]]:
    """(int8 grid rows x cols, resolution, origin) of an OccupancyGrid; refuses a rotated
    origin (the planner's cells are axis-aligned with the map frame)."""
    info = msg.info
    q = info.origin.orientation
    yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
    if abs(yaw) > 1e-6:
        raise ValueError(f"map origin is rotated by {yaw:.4f} rad; the planner needs yaw 0")
    grid = np.asarray(msg.data, dtype=np.int8).reshape(int(info.height), int(info.width))
    return grid, float(info.resolution), (float(info.origin.position.x),
                                          float(info.origin.position.y))


class WaypointBridge:
    """The node's logic: the latest map, the latest pose, a ``Planner``; ``update`` returns a
    goal to publish when one is due, else None."""

    def __init__(self, planner: Planner, arrive_tolerance_m: float = 0.25) -> None:
        self.planner = planner
        self.tol = float(arrive_tolerance_m)
        self.map: Any = None
        self.pose: tuple[float, float] | None = None
        self.yaw = 0.0
        self.goal: Goal | None = None
        self.hits: set[tuple[int, int]] = set()
        """LiDAR hit points seen so far, map frame, in whole centimetres."""

    def on_map(self, msg: Any) -> Goal | None:
        self.map = msg
        return self.update()

    def on_pose(self, x: float, y: float, yaw: float = 0.0) -> Goal | None:
        self.pose, self.yaw = (float(x), float(y)), float(yaw)
        return self.update()

    def on_scan(self, msg: Any) -> None:
        """Keep the scan's hit points (returns in [range_min, range_max)) in the map frame,
        placed at the latest pose."""
        if self.pose is None:
            return
        r = np.asarray(msg.ranges, dtype=float)
        a = self.yaw + float(msg.angle_min) + np.arange(len(r)) * float(msg.angle_increment)
        ok = np.isfinite(r) & (r >= float(msg.range_min)) & (r < float(msg.range_max))
        x = self.pose[0] + r[ok] * np.cos(a[ok])
        y = self.pose[1] + r[ok] * np.sin(a[ok])
        self.hits.update(zip(np.rint(x * 100).astype(int).tolist(),
                             np.rint(y * 100).astype(int).tolist(), strict=True))

    def obstacles(self) -> np.ndarray | None:
        """The hit points for the planner's body checks; None before any scan (the planner
        then takes the map's occupied cells)."""
        return np.array(sorted(self.hits), dtype=float) / 100.0 if self.hits else None

    def due(self) -> bool:
        """A map and a pose are known, and no goal is pending or the robot reached it."""
        if self.map is None or self.pose is None:
            return False
        if self.goal is None:
            return True
        return math.hypot(self.pose[0] - self.goal.x, self.pose[1] - self.goal.y) <= self.tol

    def update(self) -> Goal | None:
        if not self.due():
            return None
        grid, res, origin = grid_of(self.map)
        wp = self.planner.plan(grid, res, origin, self.pose, obstacles_xy_m=self.obstacles())
        dx, dy = wp.x_m - self.pose[0], wp.y_m - self.pose[1]
        yaw = math.atan2(dy, dx) if wp.move != 4 else 0.0
        self.goal = Goal(str(self.map.header.frame_id), wp.x_m, wp.y_m, yaw, wp)
        return self.goal


def main() -> None:  # pragma: no cover - needs a ROS 2 install
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import OccupancyGrid, Odometry
    from rclpy.node import Node
    from sensor_msgs.msg import LaserScan

    class PlannerNode(Node):
        def __init__(self) -> None:
            super().__init__("trailblaze_planner")
            p = {k: self.declare_parameter(k, v).value for k, v in (
                ("explorer", "tour"), ("cell_m", 1.0), ("footprint_x_m", 0.45),
                ("footprint_y_m", 0.22), ("lidar_range_m", 5.0), ("greedy", True),
                ("arrive_tolerance_m", 0.25), ("seed", 0))}
            planner = Planner(p["explorer"], cell_m=p["cell_m"],
                              footprint_m=(p["footprint_x_m"], p["footprint_y_m"]),
                              lidar_range_m=p["lidar_range_m"], greedy=p["greedy"])
            planner.reset(seed=p["seed"])
            self.bridge = WaypointBridge(planner, p["arrive_tolerance_m"])
            self.pub = self.create_publisher(PoseStamped, "/next_waypoint", 1)
            self.create_subscription(OccupancyGrid, "/map", self._map, 1)
            self.create_subscription(Odometry, "/odom", self._odom, 10)
            self.create_subscription(LaserScan, "/scan", self.bridge.on_scan, 10)

        def _map(self, msg: OccupancyGrid) -> None:
            self._publish(self.bridge.on_map(msg))

        def _odom(self, msg: Odometry) -> None:
            pos, q = msg.pose.pose.position, msg.pose.pose.orientation
            yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
            self._publish(self.bridge.on_pose(pos.x, pos.y, yaw))

        def _publish(self, goal: Goal | None) -> None:
            if goal is None:
                return
            out = PoseStamped()
            out.header.stamp = self.get_clock().now().to_msg()
            out.header.frame_id = goal.frame_id
            out.pose.position.x, out.pose.position.y = goal.x, goal.y
            out.pose.orientation.z = math.sin(goal.yaw / 2)
            out.pose.orientation.w = math.cos(goal.yaw / 2)
            self.pub.publish(out)
            w = goal.waypoint
            self.get_logger().info(f"waypoint ({goal.x:.2f}, {goal.y:.2f}) move {w.move}"
                                   f"{' (filtered)' if w.filtered else ''} {w.reason}")

    rclpy.init()
    node = PlannerNode()
    try:
        rclpy.spin(node)
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    main()
