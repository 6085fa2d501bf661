"""What identifies a run: file digests, package versions, the checkpoint an explorer loaded."""

from __future__ import annotations

import hashlib
import platform
from importlib import metadata
from pathlib import Path
from typing import Any

from trailblaze.sim.run.scenario_model import Scenario
from trailblaze.sim.run.setup import resolve_checkpoint

_PACKAGES = ("trailblaze", "mujoco", "numpy", "torch", "rerun-sdk", "pydantic")


def sha256_file(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def versions() -> dict[str, str]:
    """Versions of Python and the packages a run depends on."""
    out = {"python": platform.python_version()}
    for p in _PACKAGES:
        try:
            out[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            out[p] = "absent"
    return out


def checkpoint_identity(s: Scenario, explorer: Any, base: Path | None) -> dict[str, str] | None:
    """{"path", "sha256"} of the GNN checkpoint the explorer loaded; None for baselines."""
    if s.explorer.name not in ("sga", "sga-paper"):
        return None
    path = getattr(explorer, "checkpoint_path", None)
    if path is None:
        path = resolve_checkpoint(s, base)
    p = Path(path)
    return {"path": str(p), "sha256": sha256_file(p) if p.is_file() else "missing"}
