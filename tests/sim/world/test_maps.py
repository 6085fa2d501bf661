"""Arenas from map files: map_server YAML + PGM / PNG, resampling, merged walls, broken maps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import build_setting, run_scenario
from trailblaze.sim.scenario.loading import load_scenario
from trailblaze.sim.world.maps import merge_cells, resample

# The floor plan the tests draw, in map_server format.
RES = 0.05
"""Metres per pixel."""
ORIGIN = (-3.2, 1.7)
"""Map-frame (x, y) of the image's lower-left corner: not zero, on purpose."""


def floor_plan(room_m: tuple[float, float] = (5.0, 4.0), wall_m: float = 0.1,
               door_m: float = 1.2, margin_m: float = 0.5, door_at_m: float = 0.4
               ) -> np.ndarray:
    """Grey image (row 0 = top): unknown (205) around, walls black (0), rooms white (254):
    two rooms side by side, the wall between them with a door of ``door_m`` starting
    ``door_at_m`` above the rooms' south wall (near a corner: the second room is not seen
    whole through it)."""
    px = round(1 / RES)
    w_room, h_room = (round(v * px) for v in room_m)
    t, m, door = round(wall_m * px), round(margin_m * px), round(door_m * px)
    inner_w, inner_h = 2 * w_room + t, h_room
    img = np.full((inner_h + 2 * t + 2 * m, inner_w + 2 * t + 2 * m), 205, dtype=np.uint8)
    img[m:m + inner_h + 2 * t, m:m + inner_w + 2 * t] = 0
    img[m + t:m + t + inner_h, m + t:m + t + inner_w] = 254
    x_mid = m + t + w_room  # the dividing wall's first column
    img[m + t:m + t + inner_h, x_mid:x_mid + t] = 0
    y0 = m + t + inner_h - round(door_at_m * px) - door  # image rows grow southwards
    img[y0:y0 + door, x_mid:x_mid + t] = 254
    return img


def write_map(folder: Path, img: np.ndarray | None = None, name: str = "plan",
              **fields: object) -> Path:
    """``folder/NAME.pgm`` and ``folder/NAME.yaml`` (map_server fields, overridable);
    returns the YAML's path."""
    from PIL import Image

    img = floor_plan() if img is None else img
    Image.fromarray(img).save(folder / f"{name}.pgm")
    doc = {"image": f"{name}.pgm", "resolution": RES, "origin": [*ORIGIN, 0.0], "negate": 0,
           "occupied_thresh": 0.65, "free_thresh": 0.196, **fields}
    lines = [f"{k}: {v!r}" if isinstance(v, str) else f"{k}: {v}" for k, v in doc.items()]
    path = folder / f"{name}.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


SCENARIO = """\
name: plan
arena:
  kind: map
  cell_size_m: 0.5
  map: {{file: {file}, wall_height_m: 1.0{extra}}}
robot:
  lidar: {{range_m: 3.0}}
explorer: {{name: utility}}
locomotion: {loc}
limits: {{max_decisions: {n}, target_coverage: 0.98}}
"""


def _scenario(tmp_path: Path, file: str = "plan.yaml", loc: str = "planar", n: int = 200,
              extra: str = "") -> Path:
    p = tmp_path / "sc.yaml"
    p.write_text(SCENARIO.format(file=file, loc=loc, n=n, extra=extra), encoding="utf-8")
    return p


def test_resample_any_resolution() -> None:
    free = np.zeros((4, 6), dtype=bool)
    occ = np.zeros((4, 6), dtype=bool)
    free[:, :3] = True  # left half free, one occupied pixel at the top right
    occ[0, 5] = True
    f, o = resample(free, occ, 0.25, 0.5)  # 2 x 2 pixels per cell
    assert f.shape == (2, 3)
    assert f[:, 0].all() and not f[:, 2].any()
    assert o[1, 2] and o.sum() == 1  # the image's top row is the grid's last row
    # a cell of 1.5 pixels: every pixel it overlaps counts; coarser pixels than cells work too
    f, o = resample(free, occ, 0.5, 0.25)
    assert f.shape == (8, 12) and o.sum() == 4 and f[:, :6].all()


def test_merge_cells_exact_and_few() -> None:
    img = floor_plan()
    yaml_free = img > 250
    mask = ~resample(yaml_free, img < 10, RES, 0.5)[0]
    rects = merge_cells(mask)
    cover = np.zeros_like(mask, dtype=int)
    for i0, j0, i1, j1 in rects:
        cover[i0:i1, j0:j1] += 1
    assert (cover == mask).all()  # exactly the solid cells, each once
    assert len(rects) <= 12 < mask.sum() / 4


def test_floor_plan_arena(tmp_path: Path) -> None:
    write_map(tmp_path)
    sc = _scenario(tmp_path, extra=", start_m: [-1.0, 4.0]")
    s = load_scenario(sc)
    arena, start, _ = build_setting(s, str(sc))
    # size and frame from the map: the known part (walls and rooms, 10.3 x 4.2 m at 0.05 m
    # pixels) in 0.5 m cells and a ring of one unknown cell; the corner one cell before the
    # unknown margin ends
    assert arena.grid.shape == (11, 23) and arena.spec.size_m == (11.5, 5.5)
    assert arena.offset_m == pytest.approx((ORIGIN[0], ORIGIN[1]))
    assert arena.world.occupied[[0, -1]].all() and arena.world.occupied[:, [0, -1]].all()
    assert len(arena.world.boxes) <= 12
    x, y = arena.grid.cell_center(*start)
    assert abs(x + arena.offset_m[0] + 1.0) <= 0.25 and abs(y + arena.offset_m[1] - 4.0) <= 0.25
    cyl, boxes, walls = arena.placed()
    assert np.allclose(boxes[:, 2], 0.5) and np.allclose(boxes[:, 5], 0.5)  # wall_height_m


@pytest.mark.parametrize("loc", ["planar", "legged"])
def test_floor_plan_runs(tmp_path: Path, loc: str) -> None:
    write_map(tmp_path)
    sc = _scenario(tmp_path, loc=loc, n=200 if loc == "planar" else 12)
    got = run_scenario(load_scenario(sc), scenario_path=sc, handle_signals=False).summary
    assert got["collisions"] == 0 and got["status"] != "error", got["reason"]
    if loc == "planar":
        assert got["coverage"] >= 0.9, got
        assert got["status"] in ("target_reached", "explored"), got["reason"]


def test_plain_image(tmp_path: Path) -> None:
    Image.fromarray(floor_plan()).save(tmp_path / "plan.png")
    sc = _scenario(tmp_path, file="plan.png", extra=", resolution_m: 0.05")
    arena, _, _ = build_setting(load_scenario(sc), str(sc))
    assert arena.grid.shape == (11, 23)


@pytest.mark.parametrize(("case", "field", "needle"), [
    ("missing_image", "arena.map.file", "no such image file"),
    ("bad_thresh", "free_thresh", "must be below occupied_thresh"),
    ("nothing_free", "arena.map.file", "no free cell"),
    ("no_resolution", "arena.map.resolution_m", "needs its resolution"),
    ("rotated", "origin", "yaw must be 0"),
    ("bad_start", "arena.map.start_m", "not on a free cell"),
    ("missing_yaml", "arena.map.file", "no such file"),
])
def test_broken_map_exits_2(tmp_path: Path, case: str, field: str, needle: str,
                            one_line) -> None:
    file, extra = "plan.yaml", ""
    if case == "missing_image":
        write_map(tmp_path, image="gone.pgm")
    elif case == "bad_thresh":
        write_map(tmp_path, free_thresh=0.8)
    elif case == "nothing_free":
        write_map(tmp_path, img=np.zeros((40, 40), dtype=np.uint8))
    elif case == "no_resolution":
        Image.fromarray(floor_plan()).save(tmp_path / "plan.png")
        file = "plan.png"
    elif case == "rotated":
        write_map(tmp_path, origin=[0.0, 0.0, 0.5])
    elif case == "bad_start":
        write_map(tmp_path)
        extra = ", start_m: [-3.1, 1.8]"  # the unknown margin
    else:
        file = "gone.yaml"
    sc = _scenario(tmp_path, file=file, extra=extra)
    out = tmp_path / "out"
    assert main(["run", str(sc), "--rrd", str(out / "r.rrd"), "--summary", str(out / "s.json"),
                 "--no-progress"]) == 2
    one_line(str(sc), field, needle)
    assert not out.exists()


def test_map_only_with_kind_map(tmp_path: Path, one_line) -> None:
    p = tmp_path / "x.yaml"
    p.write_text("name: x\narena: {map: {file: a.yaml}}\n", encoding="utf-8")
    assert main(["run", str(p), "--no-progress"]) == 2
    one_line("arena.map", "only for kind map")
