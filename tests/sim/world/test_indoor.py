"""Generated buildings: seeded layouts, exact walls, doors, and each hazard doing what it says."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy import ndimage

from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.scenario.loading import parse_scenario
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.indoor import draw_building
from trailblaze.sim.world.lidar import MujocoLidar
from trailblaze.sim.world.spec import ArenaSpec
from trailblaze.sim.world.surfaces import SurfaceModel


def _spec(**indoor) -> ArenaSpec:
    return ArenaSpec.model_validate_json(json.dumps({
        "kind": "indoor", "size_m": (16.0, 12.0), "cell_size_m": 0.5, "indoor": indoor}))


def _arena(seed: int = 0, **indoor):
    return build_arena(_spec(**indoor), np.random.default_rng(seed))


def test_seeded_and_exact() -> None:
    a, b, c = _arena(3), _arena(3), _arena(4)
    assert np.array_equal(a.world.occupied, b.world.occupied)
    assert not np.array_equal(a.world.occupied, c.world.occupied)
    bld = draw_building(_spec(), np.random.default_rng(3))
    assert len(bld.boxes) < 25 < a.world.occupied.sum()  # merged walls
    # every room and the corridor one 4-connected free region: all doors open
    labels, n = ndimage.label(a.world.free)
    assert n == 1
    for wr, _, w in bld.doors:
        assert w == 3 and not a.world.occupied[wr].all()


def test_narrow_doors_are_one_cell() -> None:
    bld = draw_building(_spec(narrow_doors=1.0), np.random.default_rng(0))
    assert {w for _, _, w in bld.doors} == {1}


def _scan_from(arena, xy, yaw=0.0):
    model, data, info = build_world(arena, "planar", xy, yaw)
    mujoco.mj_forward(model, data)
    lidar = MujocoLidar(model, 720, 8.0, site=info.lidar_site)
    lidar.surfaces = SurfaceModel.of_arena(arena, model)
    return model, lidar, lidar.scan(data)


def test_glass_gives_no_return() -> None:
    arena = _arena(0, glass_panels=6)
    glass = [k for k, m in enumerate(arena.materials) if m == "glass"]
    assert glass and all(arena.box_kinds[k] == "glass" for k in glass)
    cx, cy, hx, hy = arena.world.boxes[glass[0]]
    assert arena.world.occupied[arena.world_to_cell((cx, cy))]  # the truth knows the pane
    corridor = (cx, cy + 1.5) if arena.world.free[arena.world_to_cell((cx, cy + 1.5))] else (
        cx, cy - 1.5)
    model, lidar, scan = _scan_from(arena, corridor)
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"box_{glass[0]}")
    assert gid >= 0 and gid not in set(lidar.geomid.tolist())
    towards = np.abs(np.angle(np.exp(1j * (scan.angles - np.arctan2(cy - corridor[1],
                                                                    cx - corridor[0]))))) < 0.02
    assert (scan.ranges[towards] > 1.6).all()  # the beam goes through the pane


def test_dark_surfaces_short_range_and_clustered_dropout() -> None:
    arena = _arena(1, dark={"fraction": 1.0, "range_m": 2.0, "dropout": 0.0})
    assert set(arena.materials) == {"dark"}
    start = arena.grid.cell_center(*np.argwhere(arena.world.free)[0])
    _, lidar, scan = _scan_from(arena, start)
    r = scan.ranges
    dark = lidar.surfaces.is_dark[lidar.geomid] & ~(r >= scan.max_range)  # hits, not misses
    assert dark.any() and np.isnan(r[dark]).any()  # far dark walls: no return
    assert (np.nan_to_num(r[dark]) <= 2.0 + 1e-9).all()
    assert not np.isnan(r[~dark]).any()  # the (matte) boundary walls: all returns
    # dropout: by surface, all of a surface's beams at once, never some of them
    surf = SurfaceModel(np.array([3, 5]), 10, arena.spec.indoor.dark.model_copy(
        update={"dropout": 0.5}))
    geomid = np.array([3] * 50 + [5] * 50 + [-1] * 20, dtype=np.int32)
    ranges = np.concatenate([np.full(100, 1.0), np.full(20, 8.0)])
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(40):
        out = surf.apply(geomid, ranges, 8.0, rng)
        a, b = np.isnan(out[:50]), np.isnan(out[50:100])
        assert a.all() or not a.any()
        assert b.all() or not b.any()
        assert not np.isnan(out[100:]).any()
        seen.add((bool(a[0]), bool(b[0])))
    assert len(seen) == 4


def test_furniture_legs_thin_tops_above_scan_plane() -> None:
    arena = _arena(2, furniture={"tables_per_room": [1, 2], "chairs_per_table": 2})
    assert len(arena.world.circles) >= 8 and np.allclose(arena.world.circles[:, 2], 0.015)
    tops = arena.tops
    assert len(tops) * 4 == len(arena.world.circles)
    assert (tops[:, 2] - tops[:, 5] > 0.385).all()  # above the Go1's scan plane
    refs = {r.name for r in arena.obstacle_refs()}
    assert {f"top_{k}" for k in range(len(tops))} <= refs  # the body can touch them


def test_low_obstacles_under_scan_plane() -> None:
    arena = _arena(0, low_obstacles=5, low_height_m=0.12)
    low = [k for k, m in enumerate(arena.box_kinds) if m == "low"]
    assert len(low) == 5 and np.allclose(arena.box_z[low, 1], 0.12)
    for k in low:
        assert arena.world.occupied[arena.world_to_cell(arena.world.boxes[k, :2])]


def test_indoor_runs_planar() -> None:
    s = parse_scenario({"name": "ind", "seed": 5, "arena": {
        "kind": "indoor", "size_m": [12.0, 10.0], "cell_size_m": 0.5},
        "locomotion": "planar", "limits": {"max_decisions": 400}})
    got = run_scenario(s, handle_signals=False).summary
    assert got["collisions"] == 0 and got["status"] == "target_reached", got["reason"]


@pytest.mark.parametrize(("sets", "needle"), [
    (["arena.size_m=[4.0, 3.0]"], "too small"),
    (["arena.obstacles.cylinders.count=3"], "only for kind forest"),
    (["arena.indoor.room_m=[5.0, 3.0]"], "need min <= max"),
    (["arena.indoor.narrow_doors=2"], "must be <= 1"),
])
def test_bad_indoor_exits_2(tmp_path: Path, sets: list[str], needle: str, one_line) -> None:
    p = tmp_path / "x.yaml"
    p.write_text("name: x\narena: {kind: indoor, size_m: [12.0, 10.0], cell_size_m: 0.5}\n",
                 encoding="utf-8")
    args = [a for s in sets for a in ("--set", s)]
    assert main(["run", str(p), "--no-progress", *args]) == 2
    one_line("arena.", needle)
