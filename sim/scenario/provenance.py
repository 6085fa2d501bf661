"""What identifies a run: file digests, package versions, the checkpoint an explorer loaded.

It imports nothing of the project, so that every module (the scenario loader included) can
take its digests from here.
"""

from __future__ import annotations

import hashlib
import platform
from importlib import metadata
from pathlib import Path

_PACKAGES = ("trailblaze", "mujoco", "numpy", "torch", "rerun-sdk", "pydantic")


def sha256_file(path: str | Path) -> str:
    """sha256 hex digest of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def versions() -> dict[str, str]:
    """Versions of Python and the packages a run depends on."""
    out = {"python": platform.python_version()}
    for p in _PACKAGES:
        try:
            out[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            out[p] = "absent"
    return out


def checkpoint_identity(path: str | Path) -> dict[str, str]:
    """{"path", "sha256"} of a checkpoint file; the digest is "missing" when there is none."""
    p = Path(path)
    return {"path": str(p), "sha256": sha256_file(p) if p.is_file() else "missing"}
