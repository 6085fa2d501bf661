"""``trailblaze render``: a recorded run as MP4, by a deterministic replay of its scenario and seed
drawn with MuJoCo's offscreen renderer (a camera that follows the trunk)."""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path
from typing import Any

from trailblaze import console
from trailblaze.sim.errors import InputError

log = console.logger(__name__)
HELP = "a recording (.rrd) as MP4 video: its run replayed and drawn offscreen by MuJoCo"
EXAMPLES = """\
examples:
  trailblaze render runs/quick/run.rrd --out run.mp4
  trailblaze render runs/quick/run.rrd --out run.mp4 --size 1280x720 --distance 4
  MUJOCO_GL=osmesa trailblaze render run.rrd --out run.mp4   another offscreen backend
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "render", help=HELP,
        description="Re-run the recording's scenario as run (its summary's scenario_effective: "
        "the same seed, explorer and overrides) and draw every body pose (the recording's pose "
        "rate, which is the video's frame rate) with MuJoCo's offscreen renderer "
        "(MUJOCO_GL, default egl). The replay must match the recording (its decisions and "
        "the coverage after each), otherwise exit 1. Needs the video extra "
        "(pip install 'trailblaze[video]': imageio, imageio-ffmpeg). docs/INSPECT.md.",
        epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("rrd", metavar="RUN.rrd", help="recording written by trailblaze run")
    p.add_argument("--out", metavar="MP4", required=True, help="video file to write (.mp4)")
    p.add_argument("--size", metavar="WxH", default="640x480", help="frame size (default "
                   "640x480; even numbers)")
    p.add_argument("--distance", type=float, metavar="M", default=3.0,
                   help="camera distance from the trunk in metres (default 3)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(f"{text!r} is not WxH, e.g. 640x480", field="--size") from None
    if not (16 <= w <= 3840 and 16 <= h <= 2160 and w % 2 == 0 and h % 2 == 0):
        raise InputError(f"{text!r}: width 16..3840 and height 16..2160, even numbers",
                         field="--size")
    return w, h


def run(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: no display needed
    if not str(args.out).lower().endswith(".mp4"):
        raise InputError("the video is written as MP4: name a .mp4 file", field="--out")
    width, height = _size(args.size)
    if not 0.2 <= args.distance <= 50:
        raise InputError(f"{args.distance} is out of range; allowed: 0.2..50 m",
                         field="--distance")
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401  (the ffmpeg binary imageio writes MP4 with)
    except ImportError:
        raise InputError("needs imageio and imageio-ffmpeg: pip install 'trailblaze[video]'",
                         field="--out") from None
    from trailblaze.sim.inspect import render as replay

    scenario, recorded = replay.replay_scenario(args.rrd)  # bad input: before any output
    try:
        replay.check_gl()
    except Exception as err:  # the backend's own error types (GLError, NullFunctionError, ...)
        log.error(f"trailblaze render: no offscreen OpenGL with MUJOCO_GL="
                  f"{os.environ.get('MUJOCO_GL')} ({type(err).__name__}: "
                  f"{str(err).splitlines()[0] if str(err) else ''}); try MUJOCO_GL=egl "
                  "(apt-get install libegl1) or MUJOCO_GL=osmesa (libosmesa6)")
        return 1
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    bar = None
    if not args.no_progress and console.interactive():
        bar = console.progress(total=recorded.get("decisions") or None, unit="dec",
                               desc="rendering")
    fps = float(scenario.recording.body_pose_rate_hz)
    try:
        with tempfile.TemporaryDirectory(prefix="trailblaze-render-") as tmp:
            with imageio.get_writer(str(out), fps=fps, codec="libx264", quality=7,
                                    macro_block_size=1) as writer:
                done = replay.render_recording(
                    args.rrd, writer.append_data, Path(tmp),
                    replay.Camera(width=width, height=height, distance_m=args.distance),
                    on_progress=(lambda p: _update(bar, p)) if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    if done.summary["status"] == "error":
        log.error(f"trailblaze render: the replay failed ({done.summary['reason']})")
        return 1
    why = replay.mismatch(recorded, done.summary)
    if why is not None:
        log.error(f"trailblaze render: the replay differs from the recording ({why}); the "
                  f"video {out} shows the replay, not the recorded run")
        return 1
    log.info(f"{out}: {done.frames} frames at {done.fps:g} fps "
             f"({done.frames / done.fps:.1f} s), {done.summary['decisions']} decisions; the "
             "replay matches the recording")
    return 0


def _update(bar: Any, p: Any) -> None:
    bar.n = p.decisions
    bar.set_postfix_str(f"cov {p.coverage:.3f} sim {p.sim_time_s:.0f}s", refresh=False)
    bar.refresh()
