"""Tests of the MuJoCo arena: spec validation, ground truth, MjSpec world and robot start."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trailblaze.policy.mapping.worlds import WorldError, rasterize
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.world.arena import (
    FLOOR_GEOM_GROUP,
    WALL_NAMES,
    ArenaSpec,
    BoxSpec,
    CylinderSpec,
    WallSpec,
    build_arena,
    build_world,
)

SMALL = ArenaSpec(size=(12.0, 10.0), cylinders=CylinderSpec(count=5, radius=(0.4, 1.0)))
KINDS = {
    "cylinders": SMALL,
    "boxes": dataclasses.replace(
        SMALL, cylinders=CylinderSpec(count=0), boxes=BoxSpec(count=6, half=(0.25, 0.6))
    ),
    "explicit": ArenaSpec(
        size=(6.0, 5.0),
        cylinders=CylinderSpec(count=0),
        circles=((4.0, 2.5, 0.5),),
        box_list=((1.5, 1.0, 0.5, 0.25), (2.0, 4.0, 0.3, 0.3)),
    ),
    "no_walls": dataclasses.replace(SMALL, walls=WallSpec(enabled=False)),
    "mixed": dataclasses.replace(
        SMALL, boxes=BoxSpec(count=2), circles=((2.0, 2.0, 0.5),), box_list=((9.0, 8.0, 0.5, 0.5),)
    ),
}


def _geom(model: mujoco.MjModel, name: str) -> int:
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
    assert gid >= 0, name
    return gid


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_every_spec_kind_compiles_and_matches_ground_truth(kind: str) -> None:
    spec = KINDS[kind]
    arena = build_arena(spec, np.random.default_rng(3))
    w = arena.world
    assert w.occupied.shape == spec.shape
    np.testing.assert_array_equal(
        w.occupied, rasterize(arena.grid, w.circles, w.boxes, spec.margin)
    )
    model, data, info = build_world(arena, "planar")
    refs = arena.obstacle_refs()
    assert (
        len(info.obstacles)
        == len(refs)
        == len(w.circles) + len(w.boxes) + 4 * int(spec.walls.enabled)
    )
    lidar_z = data.site(C.LIDAR_SITE).xpos[2]
    for gid, ref in info.obstacles.items():
        assert model.geom(gid).name == ref.name
        assert model.geom_group[gid] == C.WORLD_GEOM_GROUP
        assert model.geom_contype[gid] == C.OBSTACLE_CONTYPE
        assert model.geom_conaffinity[gid] == C.OBSTACLE_CONAFFINITY
        top = (
            data.geom_xpos[gid][2]
            + model.geom_size[gid][
                1 if model.geom_type[gid] == mujoco.mjtGeom.mjGEOM_CYLINDER else 2
            ]
        )
        assert top > lidar_z + 0.3
    for k, (cx, cy, r) in enumerate(w.circles):
        g = _geom(model, f"cylinder_{k}")
        np.testing.assert_allclose(data.geom_xpos[g][:2], [cx, cy])
        assert model.geom_size[g][0] == pytest.approx(r)
    for k, (cx, cy, hx, hy) in enumerate(w.boxes):
        g = _geom(model, f"box_{k}")
        np.testing.assert_allclose(data.geom_xpos[g][:2], [cx, cy])
        np.testing.assert_allclose(model.geom_size[g][:2], [hx, hy])
    floor = info.floor_geom
    assert model.geom_group[floor] == FLOOR_GEOM_GROUP
    assert model.geom_contype[floor] == C.FLOOR_CONTYPE
    walls = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in WALL_NAMES]
    assert all(g >= 0 for g in walls) == spec.walls.enabled
    assert not w.occupied[info.start_cell]


def test_walls_stand_outside_the_grid_border() -> None:
    arena = build_arena(KINDS["explicit"], np.random.default_rng(0))
    model, data, _ = build_world(arena, "planar")
    w, h = arena.spec.size
    faces = {}
    for name in WALL_NAMES:
        g = _geom(model, name)
        lo = data.geom_xpos[g] - model.geom_size[g]
        hi = data.geom_xpos[g] + model.geom_size[g]
        faces[name] = (lo, hi)
    assert faces["wall_west"][1][0] == pytest.approx(0.0)
    assert faces["wall_east"][0][0] == pytest.approx(w)
    assert faces["wall_south"][1][1] == pytest.approx(0.0)
    assert faces["wall_north"][0][1] == pytest.approx(h)


def test_same_seed_same_world_and_different_seed_differs() -> None:
    a = build_arena(ArenaSpec(), np.random.default_rng(7))
    b = build_arena(ArenaSpec(), np.random.default_rng(7))
    c = build_arena(ArenaSpec(), np.random.default_rng(8))
    np.testing.assert_array_equal(a.world.circles, b.world.circles)
    assert a.world_spec().to_xml() == b.world_spec().to_xml()
    assert not np.array_equal(a.world.circles, c.world.circles)
    assert len(a.world.circles) == 45


@settings(max_examples=60, deadline=None)
@given(
    i=st.integers(0, 9),
    j=st.integers(0, 11),
    fx=st.floats(0.0, 0.999),
    fy=st.floats(0.0, 0.999),
)
def test_world_grid_round_trip(i: int, j: int, fx: float, fy: float) -> None:
    arena = _ROUND_TRIP
    assert arena.world_to_cell(arena.cell_center(i, j)) == (i, j)
    res = arena.grid.resolution
    xy = np.array([(j + fx) * res, (i + fy) * res])
    assert arena.world_to_cell(xy) == (i, j)


_ROUND_TRIP = build_arena(
    dataclasses.replace(SMALL, size=(6.0, 5.0), cell=0.5, cylinders=CylinderSpec(count=0)),
    np.random.default_rng(0),
)


def test_robot_starts_where_asked() -> None:
    arena = build_arena(KINDS["explicit"], np.random.default_rng(0))
    xy = arena.cell_center(1, 4)
    for mode in ("planar", "legged"):
        model, data, info = build_world(arena, mode, xy, 0.5)
        np.testing.assert_allclose(data.site(C.LIDAR_SITE).xpos[:2], xy, atol=1e-9)
        assert info.start_cell == (1, 4)


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        (ArenaSpec(size=(-5.0, 5.0)), "size"),
        (ArenaSpec(size=(5.5, 5.0), cell=1.0), "size"),
        (ArenaSpec(cell=0.0), "cell"),
        (ArenaSpec(cylinders=CylinderSpec(count=-1)), "cylinders.count"),
        (ArenaSpec(cylinders=CylinderSpec(radius=(2.0, 1.0))), "cylinders.radius"),
        (
            ArenaSpec(size=(4.0, 4.0), cylinders=CylinderSpec(count=1, radius=(3.0, 3.0))),
            "cylinders.radius",
        ),
        (ArenaSpec(cylinders=CylinderSpec(height=-1.0)), "cylinders.height"),
        (ArenaSpec(boxes=BoxSpec(count=-2)), "boxes.count"),
        (ArenaSpec(boxes=BoxSpec(count=1, half=(-0.1, 0.5))), "boxes.half"),
        (ArenaSpec(circles=((60.0, 5.0, 1.0),)), "circles"),
        (ArenaSpec(circles=((5.0, 5.0, -1.0),)), "circles"),
        (ArenaSpec(box_list=((5.0, 5.0, 0.0, 1.0),)), "box_list"),
        (ArenaSpec(walls=WallSpec(thickness=-0.1)), "walls"),
        (ArenaSpec(margin=-0.5), "margin"),
    ],
)
def test_bad_spec_raises_world_error_naming_the_field(spec: ArenaSpec, field: str) -> None:
    with pytest.raises(WorldError) as err:
        build_arena(spec, np.random.default_rng(0))
    assert err.value.field == field
    assert field in str(err.value)


def test_unplaceable_obstacles_raise() -> None:
    crowded = ArenaSpec(size=(10.0, 10.0), cylinders=CylinderSpec(count=60), max_tries=5)
    with pytest.raises(WorldError) as err:
        build_arena(crowded, np.random.default_rng(0))
    assert err.value.field == "obstacles"
    walled_in = ArenaSpec(
        size=(6.0, 6.0), cylinders=CylinderSpec(count=0), box_list=((3.0, 3.0, 2.9, 2.9),)
    )
    with pytest.raises(WorldError) as err:
        build_arena(walled_in, np.random.default_rng(0))
    assert err.value.field == "obstacles"


def test_start_inside_an_obstacle_raises() -> None:
    arena = build_arena(KINDS["explicit"], np.random.default_rng(0))
    with pytest.raises(WorldError) as err:
        build_world(arena, "planar", (4.0, 2.5))
    assert err.value.field == "start"
    with pytest.raises(WorldError) as err:
        build_world(arena, "planar", (-1.0, 2.5))
    assert err.value.field == "start"
