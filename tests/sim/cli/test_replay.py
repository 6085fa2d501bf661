"""``trailblaze replay``: a ROS 2 bag the test writes itself (20 LaserScans of a room with a
pillar, ray-cast here, and the odometry of a robot crossing it) gives a recording with 20
decisions that ``inspect`` reads, a map of the room and nothing beyond its walls; bad input
is one line and exit 2."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from trailblaze.policy.mapping.grid import FREE, OCCUPIED, GridSpec
from trailblaze.sim.cli import main
from trailblaze.sim.episode.replay import REPLAY_KEYS

pytest.importorskip("rosbags")

ROOM = (-1.0, -1.0, 5.0, 4.0)  # x0, y0, x1, y1: walls on these lines
PILLAR = (2.25, 2.75, 0.2)  # x, y, radius: inside one 0.5 m cell
N_SCANS = 20
BEAMS = 360


def cast(x: float, y: float, angles: np.ndarray) -> np.ndarray:
    """Ranges from (x, y) to the room's walls and the pillar."""
    c, s = np.cos(angles), np.sin(angles)
    x0, y0, x1, y1 = ROOM
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(c > 0, (x1 - x) / c, (x0 - x) / c)
        ty = np.where(s > 0, (y1 - y) / s, (y0 - y) / s)
    r = np.minimum(np.where(np.isfinite(tx) & (tx > 0), tx, np.inf),
                   np.where(np.isfinite(ty) & (ty > 0), ty, np.inf))
    px, py, pr = PILLAR
    dx, dy = px - x, py - y
    b = dx * c + dy * s
    disc = b * b - (dx * dx + dy * dy - pr * pr)
    hit = (disc >= 0) & (b > 0)
    t = b - np.sqrt(np.maximum(disc, 0))
    return np.where(hit & (t < r), t, r)


def write_bag(path: Path, scan_topic: str = "/scan", odom_topic: str = "/odom") -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    LaserScan, Odometry = T["sensor_msgs/msg/LaserScan"], T["nav_msgs/msg/Odometry"]
    Header, Time = T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]
    inc = 2 * math.pi / BEAMS
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        cs = w.add_connection(scan_topic, LaserScan.__msgtype__, typestore=ts)
        co = w.add_connection(odom_topic, Odometry.__msgtype__, typestore=ts)
        for k in range(2 * N_SCANS):  # odometry at twice the scan rate
            t_ns = 10**9 + k * 250_000_000
            stamp = Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)
            x, y, yaw = 0.2 + 0.1 * k, 0.5 + 0.05 * k, 0.3
            pose = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2),
                                                             w=math.cos(yaw / 2)))
            vec = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
            odom = Odometry(
                header=Header(stamp=stamp, frame_id="odom"), child_frame_id="base_link",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose,
                                                               covariance=np.zeros(36)),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](linear=vec, angular=vec),
                    covariance=np.zeros(36)))
            w.write(co, t_ns, ts.serialize_cdr(odom, Odometry.__msgtype__))
            if k % 2:
                continue
            angles = yaw - math.pi + np.arange(BEAMS) * inc
            r = cast(x, y, angles).astype(np.float32)
            r[r > 8.0] = np.inf
            r[::37] = np.nan  # a few dropped returns
            scan = LaserScan(header=Header(stamp=stamp, frame_id="base_link"),
                             angle_min=yaw * 0 - math.pi, angle_max=math.pi - inc,
                             angle_increment=inc, time_increment=0.0, scan_time=0.1,
                             range_min=0.05, range_max=8.0, ranges=r,
                             intensities=np.zeros(0, dtype=np.float32))
            w.write(cs, t_ns + 1, ts.serialize_cdr(scan, LaserScan.__msgtype__))


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("bag") / "robot_bag"
    write_bag(path)
    return path


def test_replay_of_a_bag_with_20_scans_gives_20_decisions(bag: Path, tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]
                                                          ) -> None:
    from trailblaze.sim.inspect.tables import decision_table, load
    from trailblaze.sim.recording.reader import read_recording

    out = tmp_path / "replay.rrd"
    assert main(["-q", "replay", str(bag), "--explorer", "utility", "--cell-m", "0.5",
                 "--range-m", "6", "--footprint-m", "0.3,0.2", "--out", str(out),
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert list(summary) == list(REPLAY_KEYS)
    design = (Path(__file__).resolve().parents[3] / "docs" / "DESIGN.md").read_text("utf-8")
    assert all(f"`{k}`" in design for k in REPLAY_KEYS)
    assert summary["scans"] == N_SCANS and summary["decisions"] == N_SCANS
    assert summary["scan_topic"] == "/scan" and summary["odom_topic"] == "/odom"
    assert sum(summary["moves"]) == N_SCANS and summary["boxed_in"] == 0
    # inspect reads it back: the summary, one row per decision.
    assert main(["-q", "inspect", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == summary
    rows = decision_table(load(out))
    assert rows["decision"] == list(range(1, N_SCANS + 1))
    # Frontiers after each decision: the map of the next scan (none after the last one).
    assert all(f is not None and f > 0 for f in rows["frontiers"][:-1])
    assert rows["frontiers"][-1] is None
    # The map, as the harness maps: free inside the room only, the pillar's cells occupied.
    rec = read_recording(out, ("map/occupancy",))
    seg = np.asarray(rec.column("map/occupancy", "SegmentationImage:buffer")[-1], dtype=np.uint8)
    rows_, cols_ = summary["map_shape"]
    state = np.flipud(seg.reshape(rows_, cols_))  # the image is north up
    g = GridSpec(rows_, cols_, 0.5, tuple(summary["map_origin_m"]))
    xy = g.centers()
    x0, y0, x1, y1 = ROOM
    inside = (xy[..., 0] > x0) & (xy[..., 0] < x1) & (xy[..., 1] > y0) & (xy[..., 1] < y1)
    known_free = (state == 1) | (state == 3) | (state == 4)  # free, frontier, agent classes
    assert known_free.sum() > 40 and not (known_free & ~inside).any()
    i, j = g.world_to_cell(np.array(PILLAR[:2]))
    assert state[i, j] == 2  # occupied class
    assert FREE == 0 and OCCUPIED == 1
    # A single .mcap file reads the same.
    mcap = next(bag.glob("*.mcap"))
    out2 = tmp_path / "replay2.rrd"
    assert main(["-q", "replay", str(mcap), "--explorer", "frontier", "--out", str(out2)]) == 0
    assert "20 decisions from 20 scans" in capsys.readouterr().out


@pytest.mark.parametrize("extra, needles", [
    (["--scan-topic", "/nope"], ["--scan-topic", "/nope", "/scan"]),
    (["--odom-topic", "/scan"], ["--odom-topic", "LaserScan"]),
    (["--explorer", "nosuch"], ["--explorer", "nosuch"]),
    (["--footprint-m", "0.3"], ["--footprint-m", "HX,HY"]),
])
def test_bad_input_is_one_line(extra: list[str], needles: list[str], bag: Path, tmp_path: Path,
                               one_line) -> None:
    out = tmp_path / "r.rrd"
    assert main(["replay", str(bag), "--out", str(out), *extra]) == 2
    one_line(*needles)
    assert not out.exists()


def test_a_missing_log_is_one_line(tmp_path: Path, one_line) -> None:
    assert main(["replay", str(tmp_path / "none"), "--out", str(tmp_path / "r.rrd")]) == 2
    one_line("none", "no such file")
