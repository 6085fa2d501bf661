"""Where the package's data lives, installed or in a source checkout: one home for the paths.

The Go1 model (``trailblaze.assets``), the shipped scenarios (``trailblaze.scenarios``) and
the shipped checkpoints (``trailblaze.policy``'s ``checkpoints/``) are package data, found
through ``importlib.resources`` so that a wheel and an editable install both resolve them.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def _package_dir(name: str) -> Path:
    return Path(str(resources.files(name)))


ASSETS_DIR = _package_dir("trailblaze.assets")
"""MJCF data: ``go1/go1.xml`` and ``go1/scene_flat.xml``."""
SCENARIOS_DIR = _package_dir("trailblaze.scenarios")
"""The shipped scenario YAML files (``trailblaze scenarios`` lists them)."""
SUITES_DIR = SCENARIOS_DIR / "suites"
"""The shipped validation suites (``trailblaze validate --suite NAME``), not scenarios."""
CHECKPOINT_DIR = _package_dir("trailblaze.policy") / "checkpoints"
"""The shipped policy checkpoints (``sga.pt``, ``sga-paper.pt`` and their JSON metadata)."""


def shipped_scenarios() -> dict[str, Path]:
    """Shipped scenario name (file stem, with sub-folder: ``realism/lab``) -> its path."""
    out = {}
    for p in sorted(SCENARIOS_DIR.rglob("*.yaml")):
        if SUITES_DIR not in p.parents:
            out[p.relative_to(SCENARIOS_DIR).with_suffix("").as_posix()] = p
    return out


def shipped_suites() -> dict[str, Path]:
    """Shipped validation suite name (file stem) -> its path."""
    return {p.stem: p for p in sorted(SUITES_DIR.glob("*.yaml"))}
