"""``trailblaze calibrate``: the robot's velocity tracking (``robot.tracking``) fitted from a log
of body-frame commands and measured body velocity.

Logs: a CSV with the header ``t,cmd_vx,cmd_vy,cmd_wz,vx,vy,wz`` (s, m/s, rad/s, body frame),
or a ROS 2 bag (a folder or an ``.mcap`` / ``.db3`` file; a ROS 1 ``.bag`` too) with a
``geometry_msgs/msg/Twist`` (or ``TwistStamped``) command topic and a ``nav_msgs/msg/Odometry``
topic whose twist is the body velocity (its ``child_frame_id`` frame), read with ``rosbags``.
Commands are held until the next one (zero-order hold) and sampled at the odometry's times.

The fit (an output-error fit, so measurement noise does not bias the lag): on a uniform grid
(the log's median sample period; the log interpolated onto it) each axis's velocity is the
first-order response ``tracking.response`` to its command. For one lag shared by the three
axes the response is linear in each axis's gain, bias and initial velocity, solved by least
squares; the lag minimises the summed squared error, each axis weighted by its measured
variance (bounded scalar search over 0-2 s). ``noise_std`` is the standard deviation of each
axis's residual. Per-axis lags are fitted the same way and reported beside it.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.signal import lfilter

from trailblaze.sim.errors import InputError

COLUMNS = ("t", "cmd_vx", "cmd_vy", "cmd_wz", "vx", "vy", "wz")
AXES = ("vx", "vy", "wz")
MAX_LAG_S = 2.0
MIN_SAMPLES = 20


@dataclass(frozen=True)
class Log:
    """A log on its own sample times: t (n,) [s], cmd (n, 3) and meas (n, 3) body frame."""

    t: np.ndarray
    cmd: np.ndarray
    meas: np.ndarray


@dataclass(frozen=True)
class Fit:
    gain: tuple[float, float, float]
    lag_s: float
    bias: tuple[float, float, float]
    noise_std: tuple[float, float, float]
    lag_per_axis_s: tuple[float, float, float]
    r2: tuple[float, float, float]
    dt_s: float
    samples: int
    t: np.ndarray
    cmd: np.ndarray
    meas: np.ndarray
    model: np.ndarray

    def tracking(self) -> dict[str, Any]:
        """The ``robot.tracking`` mapping (rounded)."""
        return {"gain": [round(v, 4) for v in self.gain], "lag_s": round(self.lag_s, 4),
                "bias": [round(v, 4) for v in self.bias],
                "noise_std": [round(v, 4) for v in self.noise_std]}


def read_csv(path: Path) -> Log:
    """The CSV log; InputError naming the file and the column for anything wrong."""
    file = str(path)
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read the log: {err}", file=file, field="LOG") from None
    if not rows:
        raise InputError(f"empty; needs the header {','.join(COLUMNS)}", file=file, field="LOG")
    head = [h.strip() for h in rows[0]]
    missing = [c for c in COLUMNS if c not in head]
    if missing:
        raise InputError(f"missing column(s) {', '.join(missing)}; the header must hold "
                         f"{','.join(COLUMNS)}", file=file, field="header")
    idx = [head.index(c) for c in COLUMNS]
    data = np.empty((len(rows) - 1, len(COLUMNS)))
    for r, row in enumerate(rows[1:]):
        for k, i in enumerate(idx):
            try:
                v = float(row[i])
            except (IndexError, ValueError):
                raise InputError(f"row {r + 2}: must be a number, got "
                                 f"{row[i] if i < len(row) else ''!r}", file=file,
                                 field=COLUMNS[k]) from None
            if not math.isfinite(v):
                raise InputError(f"row {r + 2}: must be finite, got {v}", file=file,
                                 field=COLUMNS[k])
            data[r, k] = v
    return _checked(Log(data[:, 0], data[:, 1:4], data[:, 4:7]), file)


def read_bag(path: Path, cmd_topic: str, odom_topic: str) -> Log:
    """The command and odometry topics of a ROS 2 bag / MCAP (or ROS 1 bag) file."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    file = str(path)
    cmd: list[tuple[float, float, float, float]] = []
    odo: list[tuple[float, float, float, float]] = []
    try:
        with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            topics = {c.topic: c.msgtype for c in reader.connections}
            for topic, opt, want in ((cmd_topic, "--cmd-topic", ("Twist", "TwistStamped")),
                                     (odom_topic, "--odom-topic", ("Odometry",))):
                if topic not in topics:
                    raise InputError(f"no topic {topic!r} in the log; it has "
                                     f"{', '.join(sorted(topics)) or 'none'}", file=file,
                                     field=opt)
                if topics[topic].rsplit("/", 1)[-1] not in want:
                    raise InputError(f"topic {topic!r} is {topics[topic]}, not "
                                     f"{' / '.join(want)}", file=file, field=opt)
            conns = [c for c in reader.connections if c.topic in (cmd_topic, odom_topic)]
            for conn, stamp, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                t = stamp * 1e-9
                if conn.topic == cmd_topic:
                    tw = getattr(msg, "twist", msg)
                    cmd.append((t, tw.linear.x, tw.linear.y, tw.angular.z))
                else:
                    tw = msg.twist.twist
                    odo.append((t, tw.linear.x, tw.linear.y, tw.angular.z))
    except InputError:
        raise
    except Exception as err:  # a file rosbags cannot read is bad input
        msg = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError(f"cannot read the bag: {msg}", file=file, field="LOG") from None
    if not cmd or not odo:
        raise InputError("the command and odometry topics need messages", file=file,
                         field="--cmd-topic" if not cmd else "--odom-topic")
    c, o = np.array(cmd), np.array(odo)
    c = c[np.argsort(c[:, 0], kind="stable")]
    o = o[np.argsort(o[:, 0], kind="stable")]
    o = o[o[:, 0] >= c[0, 0]]  # from the first command on
    if len(o) == 0:
        raise InputError("no odometry after the first command", file=file, field="--odom-topic")
    k = np.searchsorted(c[:, 0], o[:, 0], side="right") - 1  # the command in force
    return _checked(Log(o[:, 0], c[k, 1:4], o[:, 1:4]), file)


def _checked(log: Log, file: str) -> Log:
    if len(log.t) < MIN_SAMPLES:
        raise InputError(f"{len(log.t)} samples; a fit needs at least {MIN_SAMPLES}", file=file,
                         field="LOG")
    if np.any(np.diff(log.t) <= 0):
        raise InputError("t must increase from row to row", file=file, field="t")
    return log


def _basis(u: np.ndarray, a: float) -> np.ndarray:
    """Columns whose combination g*col0 + b*col1 + v0*col2 is the first-order response."""
    n = len(u)
    if a <= 0.0:
        return np.stack([u, np.ones(n), np.zeros(n)], axis=1)
    fu = lfilter([0.0, 1.0 - a], [1.0, -a], u)
    f1 = lfilter([0.0, 1.0 - a], [1.0, -a], np.ones(n))
    return np.stack([fu, f1, a ** np.arange(n)], axis=1)


def _axis_fit(u: np.ndarray, y: np.ndarray, dt: float, lag: float) -> tuple[np.ndarray, float]:
    """(gain, bias, v0) and the squared error of one axis at ``lag``."""
    basis = _basis(u, math.exp(-dt / lag) if lag > 1e-6 else 0.0)
    cols = [0, 1, 2] if lag > 1e-6 else [0, 1]
    coef, *_ = np.linalg.lstsq(basis[:, cols], y, rcond=None)
    full = np.zeros(3)
    full[cols] = coef
    r = y - basis @ full
    return full, float(r @ r)


def _best_lag(cost: Any) -> float:
    res = minimize_scalar(cost, bounds=(0.0, MAX_LAG_S), method="bounded",
                          options={"xatol": 1e-4})
    lag = float(res.x)
    return 0.0 if cost(0.0) <= cost(lag) else lag


def fit(log: Log) -> Fit:
    """The tracking model of ``log`` (see the module docstring)."""
    dt = float(np.median(np.diff(log.t)))
    t = np.arange(log.t[0], log.t[-1] + 0.5 * dt, dt)
    # Commands: the one in force at each grid time; velocities: interpolated.
    k = np.clip(np.searchsorted(log.t, t + 1e-6 * dt, side="right") - 1, 0, len(log.t) - 1)
    u = log.cmd[k]
    y = np.stack([np.interp(t, log.t, log.meas[:, a]) for a in range(3)], axis=1)
    var = np.maximum(y.var(axis=0), 1e-12)

    def total(lag: float) -> float:
        return sum(_axis_fit(u[:, a], y[:, a], dt, lag)[1] / var[a] for a in range(3))

    lag = _best_lag(total)
    lags = tuple(_best_lag(lambda L, a=a: _axis_fit(u[:, a], y[:, a], dt, L)[1])
                 for a in range(3))
    coefs = [_axis_fit(u[:, a], y[:, a], dt, lag)[0] for a in range(3)]
    a_ = math.exp(-dt / lag) if lag > 1e-6 else 0.0
    model = np.stack([_basis(u[:, a], a_) @ coefs[a] for a in range(3)], axis=1)
    resid = y - model
    r2 = tuple(float(1.0 - resid[:, a].var() / var[a]) for a in range(3))
    return Fit(gain=tuple(float(c[0]) for c in coefs), lag_s=lag,  # type: ignore[arg-type]
               bias=tuple(float(c[1]) for c in coefs),  # type: ignore[arg-type]
               noise_std=tuple(float(v) for v in resid.std(axis=0)),  # type: ignore[arg-type]
               lag_per_axis_s=lags, r2=r2, dt_s=dt, samples=len(t),  # type: ignore[arg-type]
               t=t, cmd=u, meas=y, model=model)


def fragment(f: Fit, source: str) -> str:
    """The scenario fragment (YAML text) with the fit's figures in comments."""
    import yaml

    body = yaml.safe_dump({"robot": {"tracking": f.tracking()}}, sort_keys=False,
                          default_flow_style=None)
    lags = ", ".join(f"{a} {v:.3f} s" for a, v in zip(AXES, f.lag_per_axis_s, strict=True))
    r2 = ", ".join(f"{a} {v:.3f}" for a, v in zip(AXES, f.r2, strict=True))
    return (f"# robot.tracking fitted by trailblaze calibrate from {source}\n"
            f"# {f.samples} samples every {f.dt_s:.4f} s; one lag for the three axes "
            f"(per axis: {lags}); R^2 {r2}\n"
            "# Merge into a scenario's robot: section; planar runs apply it.\n" + body)


def plot(f: Fit, out: Path, title: str) -> None:
    """Measured velocity, the fitted response and the command, one panel per axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    units = ("m/s", "m/s", "rad/s")
    for a, ax in enumerate(axes):
        ax.plot(f.t, f.cmd[:, a], color="0.6", lw=1, label="command")
        ax.plot(f.t, f.meas[:, a], color="tab:blue", lw=0.8, label="log")
        ax.plot(f.t, f.model[:, a], color="tab:red", lw=1.2, label="fit")
        ax.set_ylabel(f"{AXES[a]} [{units[a]}]")
        ax.set_title(f"gain {f.gain[a]:.3f}, bias {f.bias[a]:+.3f}, noise "
                     f"{f.noise_std[a]:.3f}, R^2 {f.r2[a]:.3f}", fontsize=9)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{title}: lag {f.lag_s * 1000:.0f} ms")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
