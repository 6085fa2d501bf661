"""``trailblaze calibrate``: fit the robot's velocity tracking from a log of its commands and
measured body velocity; writes the ``robot.tracking`` scenario fragment and a plot."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from trailblaze.console import logger
from trailblaze.sim.errors import InputError

log = logger(__name__)

HELP = "fit robot.tracking (gain, lag, bias, noise) from a CSV or ROS 2 bag log"
EXAMPLES = """\
examples:
  trailblaze calibrate go1_log.csv --out tracking.yaml
  trailblaze calibrate rosbag2_2026_01_01/ --cmd-topic /cmd_vel --odom-topic /odom --out t.yaml
  trailblaze calibrate walk.mcap --cmd-topic /cmd_vel --odom-topic /odom --out t.yaml --json
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "calibrate", help=HELP,
        description="Fit how the robot's body velocity follows a body-frame twist command, per "
        "axis (vx, vy, wz) a gain, a bias and white noise and one first-order lag, from a log: "
        "a CSV with the header t,cmd_vx,cmd_vy,cmd_wz,vx,vy,wz (s, m/s, rad/s, body frame), or "
        "a ROS 2 bag folder / .mcap / .db3 file (or a ROS 1 .bag) with a geometry_msgs Twist "
        "command topic and a nav_msgs Odometry topic. Writes the robot.tracking scenario "
        "fragment that planar runs apply, and a plot of the fit against the log.",
        epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("log", type=Path, metavar="LOG", help="the CSV file or the bag")
    p.add_argument("--out", type=Path, required=True, metavar="TRACKING.yaml",
                   help="the scenario fragment to write")
    p.add_argument("--cmd-topic", default=None, metavar="TOPIC",
                   help="bag only: the Twist / TwistStamped command topic (e.g. /cmd_vel)")
    p.add_argument("--odom-topic", default=None, metavar="TOPIC",
                   help="bag only: the Odometry topic (e.g. /odom)")
    p.add_argument("--plot", type=Path, default=None, metavar="PNG",
                   help="the fit-vs-log figure (default: beside --out, .png)")
    p.add_argument("--json", action="store_true", help="also print the fit as JSON")
    return p


def run(args: argparse.Namespace) -> int:
    from trailblaze.sim.realism.calibrate import fit, fragment, plot, read_bag, read_csv

    src: Path = args.log
    if not src.exists():
        raise InputError("no such file or folder", file=str(src), field="LOG")
    if args.out.suffix not in (".yaml", ".yml"):
        raise InputError(f"must end in .yaml or .yml, got {str(args.out)!r}", field="--out")
    is_csv = src.is_file() and src.suffix.lower() == ".csv"
    if is_csv:
        if args.cmd_topic or args.odom_topic:
            raise InputError("--cmd-topic / --odom-topic are for bags, not a CSV log",
                             file=str(src), field="--cmd-topic")
        data = read_csv(src)
    else:
        for opt, v in (("--cmd-topic", args.cmd_topic), ("--odom-topic", args.odom_topic)):
            if not v:
                raise InputError(f"a bag needs {opt} (a CSV log ends in .csv)", file=str(src),
                                 field=opt)
        data = read_bag(src, args.cmd_topic, args.odom_topic)
    result = fit(data)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(fragment(result, src.name), encoding="utf-8")
    png = args.plot or args.out.with_suffix(".png")
    plot(result, png, src.name)
    figures = {**result.tracking(), "lag_per_axis_s": [round(v, 4) for v in result.lag_per_axis_s],
               "r2": [round(v, 4) for v in result.r2], "dt_s": round(result.dt_s, 6),
               "samples": result.samples, "out": str(args.out), "plot": str(png)}
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        tr = result.tracking()
        print(f"gain {tr['gain']}  lag_s {tr['lag_s']}  bias {tr['bias']}  "
              f"noise_std {tr['noise_std']}\nwrote {args.out} and {png}")
    return 0
