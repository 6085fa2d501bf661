"""Tests of the MuJoCo arena: spec validation, ground truth, MjSpec world and robot start."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trailblaze.policy.mapping.worlds import WorldError, rasterize
from trailblaze.sim.errors import InputError
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.scenario.loading import parse_scenario
from trailblaze.sim.world.arena import FLOOR_GEOM_GROUP, WALL_NAMES, build_arena, wall_boxes
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.spec import (
    ArenaSpec,
    BoxField,
    CylinderField,
    ExplicitObstacle,
    Obstacles,
    Walls,
)


def _cyl(x: float, y: float, r: float) -> ExplicitObstacle:
    return ExplicitObstacle(shape="cylinder", center_m=(x, y), radius_m=r)


def _box(x: float, y: float, hx: float, hy: float) -> ExplicitObstacle:
    return ExplicitObstacle(shape="box", center_m=(x, y), half_extent_m=(hx, hy))


SMALL = ArenaSpec(size_m=(12.0, 10.0),
                  obstacles=Obstacles(cylinders=CylinderField(count=5, radius_m=(0.4, 1.0))))
NOMINAL = ArenaSpec(size_m=(50.0, 50.0), obstacles=Obstacles(cylinders=CylinderField(count=45)))
KINDS = {
    "cylinders": SMALL,
    "boxes": SMALL.model_copy(update={"obstacles": Obstacles(
        boxes=BoxField(count=6, half_extent_m=(0.25, 0.6), height_m=1.0))}),
    "explicit": ArenaSpec(size_m=(6.0, 5.0), obstacles=Obstacles(
        explicit=(_cyl(4.0, 2.5, 0.5), _box(1.5, 1.0, 0.5, 0.25), _box(2.0, 4.0, 0.3, 0.3)),
        boxes=BoxField(height_m=1.0))),
    "no_walls": SMALL.model_copy(update={"walls": Walls(enabled=False)}),
    "mixed": SMALL.model_copy(update={"obstacles": Obstacles(
        cylinders=CylinderField(count=5, radius_m=(0.4, 1.0)),
        boxes=BoxField(count=2, half_extent_m=(0.25, 1.0), height_m=1.0),
        explicit=(_cyl(2.0, 2.0, 0.5), _box(9.0, 8.0, 0.5, 0.5)))}),
    "snapped": ArenaSpec(size_m=(8.0, 8.0), obstacles=Obstacles(
        cylinders=CylinderField(count=3, radius_m=(0.3, 0.45), snap_to_cells=True),
        boxes=BoxField(count=3, half_extent_m=(0.3, 0.45), height_m=1.0, snap_to_cells=True))),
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
        w.occupied, rasterize(arena.grid, w.circles, w.boxes)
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
    w, h = arena.spec.size_m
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
    a = build_arena(NOMINAL, np.random.default_rng(7))
    b = build_arena(NOMINAL, np.random.default_rng(7))
    c = build_arena(NOMINAL, np.random.default_rng(8))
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


_ROUND_TRIP = build_arena(ArenaSpec(size_m=(6.0, 5.0), cell_size_m=0.5), np.random.default_rng(0))


def test_robot_starts_where_asked() -> None:
    arena = build_arena(KINDS["explicit"], np.random.default_rng(0))
    xy = arena.cell_center(1, 4)
    for mode in ("planar", "legged"):
        model, data, info = build_world(arena, mode, xy, 0.5)
        np.testing.assert_allclose(data.site(C.LIDAR_SITE).xpos[:2], xy, atol=1e-9)
        assert info.start_cell == (1, 4)


@pytest.mark.parametrize(
    ("arena", "field"),
    [
        ({"size_m": [-5.0, 5.0]}, "arena.size_m.0"),
        ({"size_m": [5.5, 5.0], "cell_size_m": 1.0}, "arena.size_m"),
        ({"cell_size_m": 0.0}, "arena.cell_size_m"),
        ({"obstacles": {"cylinders": {"count": -1}}}, "arena.obstacles.cylinders.count"),
        ({"obstacles": {"cylinders": {"radius_m": [2.0, 1.0]}}},
         "arena.obstacles.cylinders.radius_m"),
        ({"size_m": [4.0, 4.0], "obstacles": {"cylinders": {"count": 1, "radius_m": [3.0, 3.0]}}},
         "arena.obstacles.cylinders.radius_m"),
        ({"obstacles": {"cylinders": {"height_m": -1.0}}}, "arena.obstacles.cylinders.height_m"),
        ({"obstacles": {"boxes": {"count": -2}}}, "arena.obstacles.boxes.count"),
        ({"obstacles": {"boxes": {"count": 1, "half_extent_m": [-0.1, 0.5]}}},
         "arena.obstacles.boxes.half_extent_m.0"),
        ({"obstacles": {"explicit": [{"shape": "cylinder", "center_m": [60.0, 5.0],
                                      "radius_m": 1.0}]}}, "arena.obstacles.explicit.0.center_m"),
        ({"obstacles": {"explicit": [{"shape": "cylinder", "center_m": [5.0, 5.0],
                                      "radius_m": -1.0}]}}, "arena.obstacles.explicit.0.radius_m"),
        ({"obstacles": {"explicit": [{"shape": "box", "center_m": [5.0, 5.0],
                                      "half_extent_m": [0.0, 1.0]}]}},
         "arena.obstacles.explicit.0.half_extent_m.0"),
        ({"walls": {"thickness_m": -0.1}}, "arena.walls.thickness_m"),
        ({"min_free_fraction": 0.0}, "arena.min_free_fraction"),
    ],
)
def test_bad_arena_is_refused_naming_the_scenario_field(arena: dict, field: str) -> None:
    """The arena is validated once, by its model: the error names the scenario field."""
    with pytest.raises(InputError) as err:
        parse_scenario({"name": "x", "arena": arena}, "f.yaml")
    assert err.value.field == field, str(err.value)
    assert str(err.value).startswith(f"f.yaml: {field}: ")


def test_unplaceable_obstacles_raise_with_the_scenario_field() -> None:
    crowded = ArenaSpec(size_m=(10.0, 10.0), obstacles=Obstacles(cylinders=CylinderField(count=60)))
    with pytest.raises(WorldError) as err:
        build_arena(crowded, np.random.default_rng(0), max_tries=5)
    assert err.value.field == "arena.obstacles"
    walled_in = ArenaSpec(size_m=(6.0, 6.0),
                          obstacles=Obstacles(explicit=(_box(3.0, 3.0, 2.9, 2.9),)))
    with pytest.raises(WorldError) as err:
        build_arena(walled_in, np.random.default_rng(0))
    assert err.value.field == "arena.obstacles"


def test_snapped_obstacles_sit_on_distinct_cell_centres() -> None:
    arena = build_arena(KINDS["snapped"], np.random.default_rng(4))
    centres = np.concatenate([arena.world.circles[:, :2], arena.world.boxes[:, :2]])
    assert len(centres) == 6
    np.testing.assert_allclose(centres % 1.0, 0.5)
    assert len({tuple(c) for c in centres}) == 6


def test_wall_boxes_are_the_built_walls() -> None:
    arena = build_arena(KINDS["explicit"], np.random.default_rng(0))
    model, data, _ = build_world(arena, "planar")
    for name, box in zip(WALL_NAMES, wall_boxes(arena.spec), strict=True):
        g = _geom(model, name)
        np.testing.assert_allclose(data.geom_xpos[g], box[:3])
        np.testing.assert_allclose(model.geom_size[g], box[3:])
    assert wall_boxes(KINDS["no_walls"]) is None


def test_start_inside_an_obstacle_raises() -> None:
    arena = build_arena(KINDS["explicit"], np.random.default_rng(0))
    with pytest.raises(WorldError) as err:
        build_world(arena, "planar", (4.0, 2.5))
    assert err.value.field == "start"
    with pytest.raises(WorldError) as err:
        build_world(arena, "planar", (-1.0, 2.5))
    assert err.value.field == "start"


LAB = ArenaSpec(size_m=(6.0, 5.0), walls=Walls(enabled=False), obstacles=Obstacles(
    boxes=BoxField(count=4, half_extent_m=(0.35, 0.45), height_m=0.5, snap_to_cells=True)))


def test_connected_free_redraws_only_the_draws_that_wall_a_cell_off() -> None:
    from trailblaze.policy.mapping.worlds import largest_free_region

    def walled_off(arena) -> bool:
        return int(largest_free_region(arena.world.occupied).sum()) < arena.world.n_free

    connected = LAB.model_copy(update={"connected_free": True})
    pockets = 0
    for k in range(40, 100):  # draws 48, 60, 66, 81, 82, 93 and 94 wall a cell off
        plain, fixed = (build_arena(s, np.random.default_rng(k)) for s in (LAB, connected))
        assert not walled_off(fixed)
        if walled_off(plain):
            pockets += 1
        else:  # a connected draw is kept as it was
            np.testing.assert_array_equal(fixed.world.boxes, plain.world.boxes)
    assert pockets == 7  # the lab arena does draw boxed-in cells without it


def test_connected_free_that_cannot_be_met_names_the_field() -> None:
    corner = LAB.model_copy(update={"connected_free": True, "obstacles": Obstacles(
        explicit=(_box(1.5, 0.5, 0.45, 0.45), _box(0.5, 1.5, 0.45, 0.45)))})
    with pytest.raises(WorldError) as err:
        build_arena(corner, np.random.default_rng(0), max_tries=3)
    assert err.value.field == "arena.connected_free"
