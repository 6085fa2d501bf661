"""``trailblaze calibrate``: known tracking recovered from a synthetic CSV log and from a ROS 2
bag the test writes; bad logs are one-line errors with exit code 2."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from trailblaze.sim.cli import main
from trailblaze.sim.realism.tracking import response
from trailblaze.sim.scenario.loading import parse_scenario

GAIN = (0.88, 0.93, 0.81)
LAG = 0.12
BIAS = (0.02, -0.012, 0.03)
NOISE = (0.03, 0.03, 0.05)
DT = 0.02


def _log(seed: int = 3, seconds: float = 60.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random step-command profile and the noisy first-order response to it."""
    rng = np.random.default_rng(seed)
    n = int(seconds / DT)
    t = np.arange(n) * DT
    cmd = np.zeros((n, 3))
    for a, top in enumerate((0.5, 0.5, 1.0)):
        k = 0
        while k < n:
            hold = int(rng.uniform(0.5, 2.0) / DT)
            cmd[k:k + hold, a] = rng.uniform(-top, top) if rng.random() > 0.2 else 0.0
            k += hold
    meas = np.stack([response(cmd[:, a], DT, GAIN[a], LAG, BIAS[a]) for a in range(3)], axis=1)
    meas += rng.normal(0.0, 1.0, meas.shape) * np.array(NOISE)
    return t, cmd, meas


def _check(out: Path) -> dict:
    tr = yaml.safe_load(out.read_text())["robot"]["tracking"]
    assert np.allclose(tr["gain"], GAIN, atol=0.05)
    assert abs(tr["lag_s"] - LAG) <= 0.030
    assert np.allclose(tr["bias"], BIAS, atol=0.015)
    assert np.allclose(tr["noise_std"], NOISE, rtol=0.25)
    return tr


def test_csv_log_recovers_gain_lag_bias(tmp_path: Path) -> None:
    t, cmd, meas = _log()
    path = tmp_path / "log.csv"
    rows = np.column_stack([t, cmd, meas])
    np.savetxt(path, rows, delimiter=",", header="t,cmd_vx,cmd_vy,cmd_wz,vx,vy,wz",
               comments="", fmt="%.6f")
    out = tmp_path / "tracking.yaml"
    assert main(["calibrate", str(path), "--out", str(out)]) == 0
    tr = _check(out)
    assert (tmp_path / "tracking.png").stat().st_size > 10_000
    # The fragment is a valid scenario field.
    s = parse_scenario({"name": "x", "locomotion": "planar", "robot": {"tracking": tr}},
                       "<test>")
    assert s.robot.tracking is not None and s.robot.tracking.lag_s == tr["lag_s"]


def test_no_lag_and_unit_gain_are_not_invented(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    n = 1500
    cmd = np.repeat(rng.uniform(-0.5, 0.5, (n // 50, 3)), 50, axis=0)
    meas = cmd + rng.normal(0.0, 0.01, cmd.shape)
    path = tmp_path / "ideal.csv"
    np.savetxt(path, np.column_stack([np.arange(n) * DT, cmd, meas]), delimiter=",",
               header="t,cmd_vx,cmd_vy,cmd_wz,vx,vy,wz", comments="")
    out = tmp_path / "t.yaml"
    assert main(["calibrate", str(path), "--out", str(out)]) == 0
    tr = yaml.safe_load(out.read_text())["robot"]["tracking"]
    assert tr["lag_s"] < 0.01 and np.allclose(tr["gain"], 1.0, atol=0.01)


def _write_bag(path: Path, t: np.ndarray, cmd: np.ndarray, meas: np.ndarray,
               storage: str) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    Twist, Vector3 = ts.types["geometry_msgs/msg/Twist"], ts.types["geometry_msgs/msg/Vector3"]
    Odometry = ts.types["nav_msgs/msg/Odometry"]
    Header, Time = ts.types["std_msgs/msg/Header"], ts.types["builtin_interfaces/msg/Time"]
    Pose, Point = ts.types["geometry_msgs/msg/Pose"], ts.types["geometry_msgs/msg/Point"]
    Quat = ts.types["geometry_msgs/msg/Quaternion"]
    PoseCov = ts.types["geometry_msgs/msg/PoseWithCovariance"]
    TwistCov = ts.types["geometry_msgs/msg/TwistWithCovariance"]
    t0 = 1_700_000_000 * 10**9
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=8, storage_plugin=plugin) as w:
        c_cmd = w.add_connection("/cmd_vel", "geometry_msgs/msg/Twist", typestore=ts)
        c_odo = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ts)
        for k in range(len(t)):
            ns = t0 + int(round(t[k] * 1e9))
            tw = Twist(linear=Vector3(x=cmd[k, 0], y=cmd[k, 1], z=0.0),
                       angular=Vector3(x=0.0, y=0.0, z=cmd[k, 2]))
            w.write(c_cmd, ns, ts.serialize_cdr(tw, "geometry_msgs/msg/Twist"))
            odo = Odometry(
                header=Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="odom"),
                child_frame_id="base",
                pose=PoseCov(pose=Pose(position=Point(x=0.0, y=0.0, z=0.0),
                                       orientation=Quat(x=0.0, y=0.0, z=0.0, w=1.0)),
                             covariance=np.zeros(36)),
                twist=TwistCov(twist=Twist(linear=Vector3(x=meas[k, 0], y=meas[k, 1], z=0.0),
                                           angular=Vector3(x=0.0, y=0.0, z=meas[k, 2])),
                               covariance=np.zeros(36)))
            # Odometry 1 ms after the command of the same tick.
            w.write(c_odo, ns + 1_000_000, ts.serialize_cdr(odo, "nav_msgs/msg/Odometry"))


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_ros2_bag_recovers_gain_lag_bias(tmp_path: Path, capsys: pytest.CaptureFixture,
                                         storage: str) -> None:
    t, cmd, meas = _log(seed=11, seconds=40.0)
    bag = tmp_path / "walk_bag"
    _write_bag(bag, t, cmd, meas, storage)
    out = tmp_path / "bag.yaml"
    assert main(["calibrate", str(bag), "--cmd-topic", "/cmd_vel", "--odom-topic", "/odom",
                 "--out", str(out), "--json"]) == 0
    _check(out)
    assert '"lag_s"' in capsys.readouterr().out
    # A topic the bag lacks: one line naming the option and the topics it has.
    code = main(["calibrate", str(bag), "--cmd-topic", "/nope", "--odom-topic", "/odom",
                 "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert "--cmd-topic" in err and "/cmd_vel" in err and "\n" not in err


@pytest.mark.parametrize("text,field", [
    ("t,cmd_vx,vx\n0,0,0\n", "header"),
    ("t,cmd_vx,cmd_vy,cmd_wz,vx,vy,wz\n" + "0,0,0,0,0,0,x\n" * 30, "wz"),
    ("t,cmd_vx,cmd_vy,cmd_wz,vx,vy,wz\n" + "0,0,0,0,0,0,0\n" * 3, "LOG"),
])
def test_bad_csv_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture, text: str,
                                    field: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    assert main(["calibrate", str(path), "--out", str(tmp_path / "t.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert str(path) in err and field in err and "\n" not in err
    assert not (tmp_path / "t.yaml").exists()
