"""A run as video: a deterministic replay of a recording's scenario and seed, drawn by MuJoCo's
offscreen renderer with a camera that follows the trunk, checked against the recording."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from trailblaze.sim.episode.runner import Progress, run_scenario
from trailblaze.sim.errors import InputError
from trailblaze.sim.recording.reader import read_summary
from trailblaze.sim.recording.writer import Recorder, RobotGeoms
from trailblaze.sim.scenario.loading import parse_scenario


@dataclass
class Camera:
    """A free camera looking at the trunk from ``distance_m``, ``azimuth_deg`` and
    ``elevation_deg`` (degrees, MuJoCo's convention: negative elevation looks down)."""

    width: int = 640
    height: int = 480
    distance_m: float = 3.0
    azimuth_deg: float = 135.0
    elevation_deg: float = -35.0


@dataclass
class Rendered:
    """What ``render_recording`` did: frames written, their rate, and the replay's summary."""

    frames: int
    fps: float
    summary: dict[str, Any]


class FrameRecorder(Recorder):
    """A recorder that also draws a frame at every body pose (the recording's pose rate)."""

    def __init__(self, path: Path, on_frame: Callable[[np.ndarray], None], cam: Camera) -> None:
        super().__init__(path)
        self.on_frame, self.cam = on_frame, cam
        self._data: mujoco.MjData | None = None
        self._renderer: mujoco.Renderer | None = None
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._camera.distance = cam.distance_m
        self._camera.azimuth = cam.azimuth_deg
        self._camera.elevation = cam.elevation_deg
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = 1  # the robot's geoms are in a group hidden by default
        self.frames = 0

    def log_robot(self, data: mujoco.MjData, geoms: RobotGeoms) -> None:
        super().log_robot(data, geoms)
        self._data = data

    def add_trail_point(self, xyz: np.ndarray, quat_wxyz: np.ndarray) -> None:
        super().add_trail_point(xyz, quat_wxyz)
        data, self._data = self._data, None
        if data is None:
            return
        if self._renderer is None:
            model = data.model
            model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.cam.width)
            model.vis.global_.offheight = max(model.vis.global_.offheight, self.cam.height)
            self._renderer = mujoco.Renderer(model, self.cam.height, self.cam.width)
        self._camera.lookat[:] = xyz
        self._renderer.update_scene(data, camera=self._camera, scene_option=self._option)
        self.on_frame(self._renderer.render())
        self.frames += 1

    def close(self) -> None:
        super().close()
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def check_gl() -> None:
    """Raise (the GL backend's own error) unless an offscreen context opens (``MUJOCO_GL``)."""
    with warnings.catch_warnings():  # glfw warns before it fails: the error says it all
        warnings.simplefilter("ignore")
        mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 16, 16).close()


def replay_scenario(rrd: str | Path) -> tuple[Any, dict[str, Any]]:
    """The scenario as run (from the recording's summary) and that summary."""
    try:
        summary = read_summary(rrd)
    except FileNotFoundError:
        raise InputError("no such file", file=str(rrd)) from None
    except (ValueError, KeyError) as err:
        raise InputError(str(err).splitlines()[0], file=str(rrd)) from None
    effective = summary.get("scenario_effective")
    if not effective:
        raise InputError("the recording holds no scenario as run (scenario_effective)",
                         file=str(rrd))
    return parse_scenario(effective, f"{rrd} (scenario_effective)"), summary


def mismatch(recorded: dict[str, Any], replayed: dict[str, Any]) -> str | None:
    """Where the replay left the recorded run (decisions, coverage per decision), or None."""
    a, b = recorded.get("coverage_at_decision") or [], replayed.get("coverage_at_decision") or []
    for k, (x, y) in enumerate(zip(a, b, strict=False)):
        if x != y:
            return f"coverage after decision {k + 1}: recorded {x}, replayed {y}"
    if recorded.get("decisions") != replayed.get("decisions") or len(a) != len(b):
        return (f"decisions: recorded {recorded.get('decisions')}, replayed "
                f"{replayed.get('decisions')}")
    return None


def render_recording(rrd: str | Path, on_frame: Callable[[np.ndarray], None], work_dir: Path,
                     cam: Camera | None = None,
                     on_progress: Callable[[Progress], None] | None = None) -> Rendered:
    """Replay the recording's run, calling ``on_frame`` with each RGB frame (H, W, 3 uint8)."""
    scenario, recorded = replay_scenario(rrd)
    rec = FrameRecorder(work_dir / "replay.rrd", on_frame, cam or Camera())
    result = run_scenario(scenario, rrd_path=None, recorder=rec, on_progress=on_progress,
                          handle_signals=False)
    return Rendered(rec.frames, scenario.recording.body_pose_rate_hz, result.summary)
