"""``trailblaze map``: a map file or a scenario's arena drawn to a PNG; bad input exits 2."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from trailblaze.sim.cli import main


def _plan(tmp_path: Path) -> Path:
    img = np.full((60, 80), 205, dtype=np.uint8)  # unknown around a walled 3 x 2 m room
    img[10:50, 10:70] = 0
    img[12:48, 12:68] = 254
    Image.fromarray(img).save(tmp_path / "room.pgm")
    y = tmp_path / "room.yaml"
    y.write_text("image: room.pgm\nresolution: 0.05\norigin: [1.0, -2.0, 0.0]\nnegate: 0\n"
                 "occupied_thresh: 0.65\nfree_thresh: 0.196\n", encoding="utf-8")
    return y


def test_map_file_to_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "room.png"
    assert main(["map", str(_plan(tmp_path)), "--cell-size", "0.25", "--out", str(out)]) == 0
    line = capsys.readouterr().out
    assert "cells of 0.25 m" in line and "corner at map (1.250, -1.750)" in line
    im = np.asarray(Image.open(out))
    assert im.ndim == 3 and im.shape[0] > 100  # a real picture, not an empty file


def test_scenario_arena_to_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "office.png"
    assert main(["map", "indoor/office", "--seed", "3", "--out", str(out)]) == 0
    assert "24 x 40 cells of 0.5 m" in capsys.readouterr().out and out.is_file()


def test_bad_map_exits_2(tmp_path: Path, one_line) -> None:
    (tmp_path / "x.yaml").write_text("image: nope.pgm\nresolution: 0.05\n", encoding="utf-8")
    assert main(["map", str(tmp_path / "x.yaml"), "--out", str(tmp_path / "o.png")]) == 2
    one_line("arena.map.file", "no such image file")
    assert main(["map", str(tmp_path / "room.png"), "--out", str(tmp_path / "o.png")]) == 2
    one_line("resolution_m", "needs its resolution")
    assert not (tmp_path / "o.png").exists()
