"""From a validated scenario to what a run needs besides its arena (``build_arena`` takes the
scenario's ``arena`` as it is): bad-input errors of the world, and the explorer."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from trailblaze.policy.explorers.plugin import PluginLoadError, is_plugin_spec, resolve_spec
from trailblaze.policy.explorers.registry import BASELINES, LEARNED, make_explorer
from trailblaze.policy.mapping.worlds import WorldError
from trailblaze.resources import CHECKPOINT_DIR
from trailblaze.sim.errors import InputError
from trailblaze.sim.go1.custom import (
    LegMap,
    RobotFileError,
    RobotSource,
    resolve_model_path,
    robot_spec_from_file,
)
from trailblaze.sim.scenario.model import Scenario


def input_error(err: WorldError, file: str) -> InputError:
    """A world-generation error as bad input; its field is already the scenario field path."""
    return InputError(err.message, file=file, field=err.field)


def robot_source(s: Scenario, file: str, check: bool = False) -> RobotSource | None:
    """The scenario's robot.model file and its names (None: the shipped Go1); ``check``: load
    it once, so a file that does not fit is an InputError naming ``file`` and the field."""
    r = s.robot
    if r.model == "go1":
        return None
    base = Path(file).resolve().parent if file != "<scenario>" else None
    legs = {k: LegMap(tuple(v.joints), v.foot) for k, v in (r.legs or {}).items()}
    mount = r.lidar_mount
    source = RobotSource(resolve_model_path(r.model, base), legs,  # type: ignore[arg-type]
                         mount.body if mount else None,
                         tuple(mount.offset) if mount else (0.0, 0.0, r.lidar.mount_height_m))
    if check:
        try:
            robot_spec_from_file(source)
        except RobotFileError as err:
            raise InputError(err.message, file=file, field=err.field) from None
    return source


def resolve_checkpoint(s: Scenario, base: Path | None) -> Path:
    """The checkpoint file a GNN explorer of this scenario loads (relative to the scenario)."""
    if s.explorer.checkpoint is None:
        return CHECKPOINT_DIR / f"{s.explorer.name}.pt"
    p = Path(s.explorer.checkpoint)
    if not p.is_absolute() and base is not None and not p.exists():
        p = base / p
    return p


def explorer_file(name: str, checkpoint: str | None = None, base: Path | None = None,
                  ) -> tuple[Path | None, str | None]:
    """(file, sha256) that identify an explorer: its checkpoint or ``.onnx`` (the shipped one
    of a learned explorer named alone), a plugin's ``.py`` file, or the module file a
    ``module:attr`` plugin resolves to; (None, None) for a built-in baseline (the package
    version identifies it) and for a file that does not exist."""
    import hashlib
    import importlib.util

    path: Path | None = None
    if checkpoint is not None:
        path = Path(checkpoint)
        if not path.is_absolute() and base is not None and not path.exists():
            path = base / path
    elif name in LEARNED:
        path = CHECKPOINT_DIR / f"{name}.pt"
    elif is_plugin_spec(name):
        target = resolve_spec(name, base).rpartition(":")[0]
        if target.endswith(".py") or "/" in target or "\\" in target:
            path = Path(target)
        else:
            try:
                found = importlib.util.find_spec(target)
            except (ImportError, ValueError):
                found = None
            origin = getattr(found, "origin", None)
            path = Path(origin) if origin and Path(origin).is_file() else None
    if path is None or not path.is_file():
        return None, None
    return path.resolve(), hashlib.sha256(path.read_bytes()).hexdigest()


def load_explorer(s: Scenario, file: str, base: Path | None) -> Any:
    name = s.explorer.name
    if name in BASELINES:
        return make_explorer(name)
    if is_plugin_spec(name):  # a relative file: from the scenario's folder, else the cwd
        try:
            return make_explorer(resolve_spec(name, base))
        except PluginLoadError as err:
            raise InputError(str(err), file=file, field="explorer.name") from None
    ckpt = resolve_checkpoint(s, base)
    if not ckpt.is_file() and s.explorer.checkpoint is None:
        raise InputError(f"the shipped checkpoint of {name!r} ({ckpt}) is missing; train it or "
                         f"choose frontier / random / a checkpoint path", file=file,
                         field="explorer.name")
    if not ckpt.is_file():
        raise InputError(f"checkpoint {str(ckpt)!r} does not exist", file=file,
                         field="explorer.checkpoint")
    target = str(ckpt) if s.explorer.checkpoint is not None else name
    import torch

    # One small graph per decision: extra intra-op threads only contend (measured on 2 cores:
    # ~450 ms per act with 2 threads beside a training job, ~8 ms with 1).
    torch.set_num_threads(1)
    try:
        return make_explorer(target, greedy=s.explorer.greedy)
    except Exception as err:  # CheckpointError and friends: a bad file is bad input
        msg = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError(f"cannot load explorer {target!r}: {msg}", file=file,
                         field="explorer.checkpoint") from None
