"""Trailblaze: safe graph-attention exploration policies, validated on a simulated MuJoCo
quadruped before hardware.

The distribution installs one import name, ``trailblaze``: the explorer is
``trailblaze.policy`` and the physics harness ``trailblaze.sim`` (in a source checkout they
are the top-level folders ``policy/`` and ``sim/``, mapped here); the Go1 model and the
shipped scenarios are package data (``trailblaze.assets``, ``trailblaze.scenarios``).
Importing this package registers the Gymnasium environments; it imports nothing heavy.
"""

from __future__ import annotations

from importlib import metadata as _metadata
from pathlib import Path as _Path

# A source checkout without an install (or a git worktree on PYTHONPATH): the halves sit
# beside this folder, so the repository root is searched for ``trailblaze.<name>`` too. An
# installed wheel holds them inside this folder and never takes this branch.
_ROOT = _Path(__file__).resolve().parent.parent
if not (_Path(__file__).resolve().parent / "policy").is_dir() and (
    _ROOT / "policy" / "__init__.py"
).is_file():
    __path__.append(str(_ROOT))  # noqa: F821 - the package's own search path

try:
    __version__ = _metadata.version("trailblaze")
except _metadata.PackageNotFoundError:  # a checkout that was never installed
    __version__ = "0+unknown"

from trailblaze.envs import register_envs  # noqa: E402

register_envs()

__all__ = ["__version__", "register_envs"]
