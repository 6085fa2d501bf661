"""What would the explorer have chosen here? A real robot's log replayed through the planner.

``replay_log`` reads a ROS 2 bag (a rosbag2 folder, or a single ``.mcap`` / ``.db3`` file) with
the ``rosbags`` package (no ROS install): ``sensor_msgs/msg/LaserScan`` and
``nav_msgs/msg/Odometry`` on the chosen topics. Each scan is one decision point: the scan is
placed at the odometry pose of its time (the latest odometry message at or before it; the
laser is taken to sit at the odometry's child frame, no TF), folded into the map as the
harness folds its own LiDAR's scans (``OccupancyMap.integrate``: the same free and hit rules,
the same body-clearance hit points), and ``trailblaze.deploy.Planner`` decides on that map
from the robot's position. The recording holds, per decision, the scan, the map, its
frontiers, the explorer's graph, a_pi and a_sigma (the entities of ``trailblaze run``, read by
``inspect`` and ``view``), and a summary (``REPLAY_KEYS``).

Ranges: NaN, below ``range_min`` or negative are no return (they prove nothing); +inf and
values at or beyond ``range_max`` (or the planner's LiDAR range, the smaller) are misses, free
up to that range. The map covers the odometry path plus the range and one cell on each side.
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from trailblaze.deploy import Planner
from trailblaze.policy.graph.paper import GraphBuilder
from trailblaze.policy.mapping.frontiers import frontier_mask
from trailblaze.policy.mapping.grid import UNKNOWN, GridSpec
from trailblaze.policy.mapping.occupancy import OccupancyMap, Scan

SCAN_TYPE = "sensor_msgs/msg/LaserScan"
ODOM_TYPE = "nav_msgs/msg/Odometry"
REPLAY_KEYS = ("kind", "log", "log_sha256", "explorer", "scan_topic", "odom_topic", "scans",
               "decisions", "interventions", "boxed_in", "moves", "known_cells",
               "frontier_cells", "cell_m", "footprint_m", "lidar_range_m", "map_origin_m",
               "map_shape", "log_duration_s", "wall_time_s")
"""The replay summary's keys (docs/DESIGN.md, "Replay summary")."""


class LogError(ValueError):
    """A log that cannot be replayed; ``str`` is one line, ``field`` the option to name."""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


@dataclass
class LogData:
    """The scans and odometry of a log, times in seconds from the log's first message."""

    scans: list[tuple[float, Any]]
    odom: np.ndarray
    """(n, 4): time, x, y, yaw."""
    duration_s: float


def _typestore() -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def read_log(path: str | Path, scan_topic: str | None = None,
             odom_topic: str | None = None) -> tuple[LogData, str, str]:
    """(data, scan topic, odometry topic) of a log; a topic left None is the only one of its
    type (``LogError`` when there are none or several)."""
    try:
        from rosbags.rosbag2 import Reader
    except ImportError:
        raise LogError("replaying a log needs the rosbags package (pip install "
                       "'trailblaze[replay]')", field="LOG") from None
    p = Path(path)
    if not p.exists():
        raise LogError("no such file or folder", field="LOG")
    ts = _typestore()
    try:
        reader = Reader(p)
        reader.open()
    except Exception as err:  # rosbags' own error types for a bad file
        raise LogError(f"not a readable ROS 2 bag ({_first_line(err)})", field="LOG") from None
    try:
        topics = {c.topic: c.msgtype for c in reader.connections}
        scan_topic = _pick(topics, scan_topic, SCAN_TYPE, "--scan-topic")
        odom_topic = _pick(topics, odom_topic, ODOM_TYPE, "--odom-topic")
        conns = [c for c in reader.connections if c.topic in (scan_topic, odom_topic)]
        scans, odom, t0, t_end = [], [], None, 0.0
        for conn, stamp, raw in reader.messages(connections=conns):
            t0 = stamp if t0 is None else t0
            t = (stamp - t0) * 1e-9
            t_end = max(t_end, t)
            msg = ts.deserialize_cdr(raw, conn.msgtype)
            if conn.topic == scan_topic:
                scans.append((t, msg))
            else:
                q = msg.pose.pose.orientation
                yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
                odom.append((t, msg.pose.pose.position.x, msg.pose.pose.position.y, yaw))
    finally:
        reader.close()
    if not scans:
        raise LogError(f"no {SCAN_TYPE} message on {scan_topic}", field="--scan-topic")
    if not odom:
        raise LogError(f"no {ODOM_TYPE} message on {odom_topic}", field="--odom-topic")
    return LogData(scans, np.array(odom, dtype=float), t_end), scan_topic, odom_topic


def _pick(topics: dict[str, str], topic: str | None, msgtype: str, option: str) -> str:
    have = sorted(t for t, m in topics.items() if m == msgtype)
    if topic is not None:
        if topics.get(topic) != msgtype:
            found = f"it holds {topics[topic]}" if topic in topics else "no such topic"
            raise LogError(f"{topic!r} is not a {msgtype} topic ({found}); {msgtype} topics: "
                           f"{', '.join(have) or 'none'}", field=option)
        return topic
    if len(have) != 1:
        raise LogError(f"{'no' if not have else 'several'} {msgtype} topics "
                       f"({', '.join(have) or 'none'}); name one with {option}", field=option)
    return have[0]


def pose_at(odom: np.ndarray, t: float) -> np.ndarray | None:
    """(x, y, yaw) of the latest odometry message at or before ``t`` (None before the first)."""
    k = int(np.searchsorted(odom[:, 0], t + 1e-9, side="right")) - 1
    return None if k < 0 else odom[k, 1:]


def to_scan(msg: Any, pose: np.ndarray, range_cap_m: float) -> Scan:
    """A LaserScan message placed at ``pose`` as the harness's ``Scan`` (module docstring)."""
    r = np.asarray(msg.ranges, dtype=float)
    n = len(r)
    angles = pose[2] + float(msg.angle_min) + np.arange(n) * float(msg.angle_increment)
    top = min(float(msg.range_max), range_cap_m) if msg.range_max > 0 else range_cap_m
    out = r.copy()
    out[~np.isfinite(r) & (r > 0)] = top  # +inf: nothing within range
    out[np.isnan(r) | (r < max(float(msg.range_min), 0.0))] = np.nan
    out[out >= top] = top
    return Scan(origin=np.asarray(pose[:2], dtype=float), angles=angles, ranges=out,
                max_range=top)


def map_grid(odom: np.ndarray, reach_m: float, cell_m: float) -> GridSpec:
    """A grid on multiples of ``cell_m`` covering the odometry path plus ``reach_m`` and a
    cell on each side."""
    lo = np.floor((odom[:, 1:3].min(axis=0) - reach_m) / cell_m - 1) * cell_m
    hi = np.ceil((odom[:, 1:3].max(axis=0) + reach_m) / cell_m + 1) * cell_m
    cols, rows = (int(round(v)) for v in (hi - lo) / cell_m)
    return GridSpec(rows, cols, cell_m, (float(lo[0]), float(lo[1])))


def replay_log(path: str | Path, planner: Planner, out: str | Path, *,
               scan_topic: str | None = None, odom_topic: str | None = None,
               seed: int = 0) -> dict[str, Any]:
    """Replay ``path`` through ``planner`` into the recording ``out``; returns the summary."""
    from trailblaze.sim.episode.platform import draw_graph
    from trailblaze.sim.recording.writer import Recorder

    t_wall = time.perf_counter()
    data, scan_topic, odom_topic = read_log(path, scan_topic, odom_topic)
    grid = map_grid(data.odom, planner.lidar_range_m, planner.cell_m)
    amap = OccupancyMap(grid, max_range_hint=planner.lidar_range_m,
                        clearance=planner.footprint_m)
    planner.reset(seed)
    rec = Recorder(out)
    moves = [0] * 9
    boxed = scans = 0
    path_cells: list[tuple[int, int]] = []
    builder = GraphBuilder()
    try:
        rec.set_time(0.0, 0)
        rec.log_text("scenario", f"# replay of {Path(path).name}: {scan_topic} + {odom_topic}, "
                     f"explorer {planner.name}, cell {planner.cell_m} m, footprint "
                     f"{list(planner.footprint_m)} m, LiDAR range {planner.lidar_range_m} m\n")
        rec.log_map_legend()
        for t, msg in data.scans:
            pose = pose_at(data.odom, t)
            if pose is None:  # before the first odometry message: nowhere to put it
                continue
            scans += 1
            scan = to_scan(msg, pose, planner.lidar_range_m)
            amap.integrate(scan)
            rec.set_time(t, planner.step)
            rec.log_scan(np.array([pose[0], pose[1], 0.3]), scan.points(), scan.hits)
            wp = planner.decide(amap, (float(pose[0]), float(pose[1])))
            if planner.context is None:  # the pose left the map: nothing to draw
                continue
            cell = planner.cell
            path_cells.append(cell)
            frontier = frontier_mask(amap.state)
            rec.log_map(grid, amap.state, frontier, cell)
            rec.add_trail_point(np.array([pose[0], pose[1], 0.3]),
                                np.array([math.cos(pose[2] / 2), 0, 0, math.sin(pose[2] / 2)]))
            cells, ei, alpha = draw_graph(planner.explorer, planner.context, cell, builder)
            rec.log_graph(grid, cells, ei, alpha)
            rec.log_decision(grid, cell, wp.proposed, wp.move, path_cells,
                             getattr(planner.explorer, "last_probs", None))
            rec.log_metrics(decisions=planner.step, interventions=planner.interventions,
                            frontiers=int(np.count_nonzero(frontier)),
                            known_cells=int(np.count_nonzero(amap.state != UNKNOWN)))
            moves[wp.move] += 1
            boxed += wp.reason == "boxed in"
        summary = {
            "kind": "replay", "log": str(path), "log_sha256": _digest(Path(path)),
            "explorer": planner.name, "scan_topic": scan_topic, "odom_topic": odom_topic,
            "scans": scans, "decisions": planner.step, "interventions": planner.interventions,
            "boxed_in": boxed, "moves": moves,
            "known_cells": int(np.count_nonzero(amap.state != UNKNOWN)),
            "frontier_cells": int(np.count_nonzero(frontier_mask(amap.state))),
            "cell_m": planner.cell_m, "footprint_m": list(planner.footprint_m),
            "lidar_range_m": planner.lidar_range_m, "map_origin_m": list(grid.origin),
            "map_shape": list(grid.shape), "log_duration_s": round(data.duration_s, 6),
            "wall_time_s": round(time.perf_counter() - t_wall, 3),
        }
        rec.log_summary(summary)
    finally:
        rec.close()
    return summary


def _digest(p: Path) -> str:
    h = hashlib.sha256()
    files = sorted(f for f in p.rglob("*") if f.is_file()) if p.is_dir() else [p]
    for f in files:
        h.update(f.read_bytes())
    return h.hexdigest()


def _first_line(err: BaseException) -> str:
    return (str(err).strip().splitlines() or [type(err).__name__])[0]
