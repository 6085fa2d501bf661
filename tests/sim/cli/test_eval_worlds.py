"""``trailblaze eval --worlds``: generated floor plans and a folder of maps in the grid world."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from trailblaze.sim.cli import main
from trailblaze.sim.world.worldsets import indoor_worlds

TINY = ["eval", "--explorer", "frontier", "--episodes", "2", "--steps", "300", "--seed", "3",
        "--workers", "1", "--quiet"]


def test_indoor_floor_plans(tmp_path: Path) -> None:
    assert main([*TINY, "--worlds", "indoor", "--size", "12", "16", "--out", str(tmp_path)]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["config"]["worlds"] == "indoor" and m["size"] == [12, 16]
    assert m["final_coverage_median"] > 0.9
    w3, w4 = indoor_worlds(12, 16)(3), indoor_worlds(12, 16)(4)
    assert w3.occupied[0].all() and not np.array_equal(w3.occupied, w4.occupied)  # by seed


def test_folder_of_maps(tmp_path: Path) -> None:
    maps = tmp_path / "maps"
    maps.mkdir()
    for k, w in enumerate((10, 14)):
        img = np.full((8 * 10, w * 10), 0, dtype=np.uint8)
        img[10:-10, 10:-10] = 254
        Image.fromarray(img).save(maps / f"m{k}.png")
        (maps / f"m{k}.yaml").write_text(f"image: m{k}.png\nresolution: 0.1\n", encoding="utf-8")
    out = tmp_path / "out"
    assert main([*TINY, "--worlds", str(maps), "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["final_coverage_median"] == pytest.approx(1.0)


@pytest.mark.parametrize(("worlds", "needle"), [("nowhere", "must be forest, indoor"),
                                                ("EMPTY", "no map .yaml")])
def test_bad_worlds_exit_2(tmp_path: Path, worlds: str, needle: str, one_line) -> None:
    if worlds == "EMPTY":
        worlds = str(tmp_path)
    assert main([*TINY, "--worlds", worlds, "--out", str(tmp_path / "o")]) == 2
    one_line("--worlds", needle)
