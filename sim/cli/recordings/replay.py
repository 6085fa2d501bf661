"""``trailblaze replay``: a real robot's log (ROS 2 bag / MCAP) replayed through the planner:
what the explorer would have chosen at each scan, recorded for ``inspect`` and ``view``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from trailblaze.sim.errors import InputError

HELP = "replay a robot's log (ROS 2 bag / MCAP: LaserScan + Odometry) through an explorer"
EXAMPLES = """\
examples:
  trailblaze replay robot_bag/ --explorer utility --out runs/replay.rrd
  trailblaze replay run.mcap --explorer sga.onnx --scan-topic /scan --odom-topic /odom \\
      --out runs/replay.rrd
  trailblaze replay run.mcap --explorer utility --scenario lab_4x5 --out r.rrd   its cell,
                                                       footprint and LiDAR range
  trailblaze inspect runs/replay.rrd --export out/     each decision as a table row
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "replay", help=HELP,
        description="Read a ROS 2 bag (a rosbag2 folder, or one .mcap / .db3 file; the rosbags "
        "package, no ROS install) with sensor_msgs/LaserScan and nav_msgs/Odometry, build the "
        "map from its scans as the harness builds it (each scan at the odometry pose of its "
        "time), and at each scan record what the explorer would have chosen (a_pi, and a_sigma "
        "after the safety filter with the body checks), with the map, its frontiers and the "
        "explorer's graph, to a recording that trailblaze inspect and view read. "
        "docs/DEPLOY.md.", epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("log", metavar="LOG", help="a rosbag2 folder, or a .mcap / .db3 file")
    p.add_argument("--explorer", metavar="E", default="tour",
                   help="any explorer: a name, a checkpoint (*.pt), an exported policy (*.onnx), "
                   "a plugin package.module:attr or path/to/file.py:attr (default tour)")
    p.add_argument("--out", type=Path, required=True, metavar="RUN.rrd",
                   help="the recording to write")
    p.add_argument("--scan-topic", metavar="T", help="LaserScan topic (default: the only one)")
    p.add_argument("--odom-topic", metavar="T", help="Odometry topic (default: the only one)")
    p.add_argument("--scenario", metavar="S", help="take cell size, footprint and LiDAR range "
                   "from this scenario (a YAML file or a shipped name)")
    p.add_argument("--cell-m", type=float, metavar="M", help="planner cell size, metres "
                   "(default 1.0, or the scenario's)")
    p.add_argument("--footprint-m", metavar="HX,HY", help="half extents of the body box, "
                   "metres (default 0.45,0.22, or the scenario's; 0,0: the grid-only filter)")
    p.add_argument("--range-m", type=float, metavar="M", help="LiDAR range cap, metres "
                   "(default 5.0, or the scenario's)")
    p.add_argument("--greedy", action="store_true", help="learned policies act greedily")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="the explorer's generator seed (default 0)")
    p.add_argument("--json", action="store_true", help="print the replay summary JSON")
    return p


def _planner_options(args: argparse.Namespace) -> dict[str, Any]:
    opts: dict[str, Any] = {"greedy": bool(args.greedy)}
    if args.cell_m is not None:
        if not args.cell_m > 0:
            raise InputError(f"must be > 0 metres, got {args.cell_m}", field="--cell-m")
        opts["cell_m"] = args.cell_m
    if args.range_m is not None:
        if not args.range_m > 0:
            raise InputError(f"must be > 0 metres, got {args.range_m}", field="--range-m")
        opts["lidar_range_m"] = args.range_m
    if args.footprint_m is not None:
        try:
            hx, hy = (float(v) for v in args.footprint_m.split(","))
        except ValueError:
            raise InputError(f"expected two numbers HX,HY >= 0, got {args.footprint_m!r}",
                             field="--footprint-m") from None
        if hx < 0 or hy < 0:
            raise InputError(f"half extents must be >= 0, got {args.footprint_m!r}",
                             field="--footprint-m")
        opts["footprint_m"] = (hx, hy)
    return opts


def _planner(args: argparse.Namespace) -> Any:
    from trailblaze.deploy import Planner

    opts = _planner_options(args)
    try:
        if args.scenario is not None:
            from trailblaze.sim.scenario.loading import load_scenario, resolve_scenario

            s = load_scenario(resolve_scenario(args.scenario))
            opts.setdefault("greedy", s.explorer.greedy)
            return Planner.from_scenario(s, explorer=args.explorer, **opts)
        return Planner(args.explorer, **opts)
    except InputError:
        raise
    except (ValueError, OSError) as err:  # PluginLoadError, OnnxModelError, CheckpointError
        raise InputError(str(err).splitlines()[0] if str(err) else "not an explorer",
                         field="--explorer") from None


def run(args: argparse.Namespace) -> int:
    from trailblaze.sim.episode.replay import LogError, replay_log

    if args.out.suffix != ".rrd":
        raise InputError(f"must end in .rrd, got {str(args.out)!r}", field="--out")
    planner = _planner(args)
    try:
        summary = replay_log(args.log, planner, args.out, scan_topic=args.scan_topic,
                             odom_topic=args.odom_topic, seed=args.seed)
    except LogError as err:
        raise InputError(str(err), file=args.log if err.field == "LOG" else None,
                         field=None if err.field == "LOG" else err.field) from None
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{args.out}: {summary['decisions']} decisions from {summary['scans']} scans, "
              f"{summary['interventions']} filtered, {summary['boxed_in']} boxed in "
              f"(trailblaze inspect {args.out})")
    return 0
