"""Fixtures of the explorer's tests: the shipped policies exported to ONNX once per module."""

from __future__ import annotations

from pathlib import Path

import pytest

from trailblaze.policy.model.checkpoints import load_checkpoint
from trailblaze.policy.model.onnx_export import export_onnx
from trailblaze.resources import CHECKPOINT_DIR


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """``sga`` and ``sga-paper`` as ONNX files written by ``export_onnx``."""
    out = tmp_path_factory.mktemp("onnx")
    paths = {}
    for name in ("sga", "sga-paper"):
        ac, meta = load_checkpoint(CHECKPOINT_DIR / f"{name}.pt")
        paths[name] = export_onnx(ac, meta, CHECKPOINT_DIR / f"{name}.pt", out / f"{name}.onnx",
                                  "test")
    return paths
