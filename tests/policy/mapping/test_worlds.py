"""Ground-truth worlds: centre rasterization, generation, starts (policy.mapping.worlds)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from trailblaze.policy.mapping.grid import GridSpec
from trailblaze.policy.mapping.worlds import (
    WorldConfig,
    WorldError,
    check_start,
    generate_world,
    largest_free_region,
    random_start,
    rasterize,
    world_from_obstacles,
)

SETTINGS = settings(max_examples=40, deadline=None)


def brute_rasterize(grid, circles, boxes, margin):
    occ = np.zeros(grid.shape, dtype=bool)
    for i in range(grid.rows):
        for j in range(grid.cols):
            x, y = grid.cell_center(i, j)
            for cx, cy, r in circles:
                if (x - cx) ** 2 + (y - cy) ** 2 <= (r + margin) ** 2:
                    occ[i, j] = True
            for cx, cy, hx, hy in boxes:
                if abs(x - cx) <= hx + margin and abs(y - cy) <= hy + margin:
                    occ[i, j] = True
    return occ


coord = st.floats(-3, 15, allow_nan=False)


@SETTINGS
@given(
    rows=st.integers(1, 12),
    cols=st.integers(1, 12),
    res=st.sampled_from([1.0, 0.5, 0.7]),
    circles=st.lists(st.tuples(coord, coord, st.floats(0.05, 4)), max_size=4),
    boxes=st.lists(st.tuples(coord, coord, st.floats(0.05, 3), st.floats(0.05, 3)), max_size=3),
    margin=st.sampled_from([0.0, 0.2]),
)
def test_rasterize_is_the_centre_rule(rows, cols, res, circles, boxes, margin) -> None:
    grid = GridSpec(rows, cols, res, (0.3, -0.4))
    c = np.array(circles, dtype=float).reshape(-1, 3)
    b = np.array(boxes, dtype=float).reshape(-1, 4)
    got = rasterize(grid, c, b, margin)
    want = brute_rasterize(grid, c, b, margin)
    # Centres lying on an obstacle boundary (to ~1e-9) may go either way numerically.
    ambiguous = np.zeros_like(want)
    for i in range(rows):
        for j in range(cols):
            x, y = grid.cell_center(i, j)
            for cx, cy, r in c:
                if abs(np.hypot(x - cx, y - cy) - (r + margin)) < 1e-9:
                    ambiguous[i, j] = True
            for cx, cy, hx, hy in b:
                ex, ey = abs(x - cx) - hx - margin, abs(y - cy) - hy - margin
                if (abs(ex) < 1e-9 and ey <= 1e-9) or (abs(ey) < 1e-9 and ex <= 1e-9):
                    ambiguous[i, j] = True
    assert np.array_equal(got[~ambiguous], want[~ambiguous])


def test_rasterize_boundary_included_by_hand() -> None:
    g = GridSpec(5, 5)
    # Circle at (2.5, 2.5) radius 1: centres at distance exactly 1 are occupied, sqrt(2) not.
    occ = rasterize(g, np.array([[2.5, 2.5, 1.0]]), np.zeros((0, 4)))
    want = np.zeros((5, 5), bool)
    want[2, 1:4] = True
    want[1:4, 2] = True
    assert np.array_equal(occ, want)
    # Box touching centres exactly on its edges.
    occ = rasterize(g, np.zeros((0, 3)), np.array([[1.0, 1.5, 0.5, 1.0]]))
    want = np.zeros((5, 5), bool)
    want[0:3, 0:2] = True
    assert np.array_equal(occ, want)
    # A circle that covers no cell centre occupies nothing, however close it comes.
    assert not rasterize(g, np.array([[1.0, 1.0, 0.7]]), np.zeros((0, 4))).any()


@pytest.mark.parametrize("seed", [0, 3, 17])
def test_generate_world_is_deterministic(seed: int) -> None:
    cfg = WorldConfig(rows=15, cols=20, circles=8, boxes=3)
    a = generate_world(np.random.default_rng(seed), cfg)
    b = generate_world(np.random.default_rng(seed), cfg)
    assert np.array_equal(a.occupied, b.occupied)
    assert np.array_equal(a.circles, b.circles)
    assert np.array_equal(a.boxes, b.boxes)
    assert a.occupied.shape == (15, 20)
    assert a.circles.shape == (8, 3) and a.boxes.shape == (3, 4)
    # The stored occupancy is the rasterization of the stored obstacles.
    assert np.array_equal(a.occupied, rasterize(a.grid, a.circles, a.boxes, a.margin))
    assert np.count_nonzero(a.largest_region()) >= cfg.min_free_fraction * 15 * 20


def test_generate_world_differs_across_seeds() -> None:
    cfg = WorldConfig(rows=15, cols=15, circles=6)
    worlds = [generate_world(np.random.default_rng(s), cfg).occupied for s in range(4)]
    assert any(not np.array_equal(worlds[0], w) for w in worlds[1:])


@SETTINGS
@given(seed=st.integers(0, 10_000), draws=st.integers(1, 5))
def test_random_start_always_in_largest_region(seed: int, draws: int) -> None:
    rng = np.random.default_rng(seed)
    world = generate_world(rng, WorldConfig(rows=12, cols=12, circles=10, radius=(0.5, 1.5)))
    labels, n = ndimage.label(world.free, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    biggest = max(np.count_nonzero(labels == k) for k in range(1, n + 1))
    for _ in range(draws):
        i, j = random_start(world, rng)
        assert world.free[i, j]
        assert np.count_nonzero(labels == labels[i, j]) == biggest
        assert world.largest_region()[i, j]
        check_start(world, (i, j))  # an accepted start


def _two_pockets():
    g = GridSpec(5, 7)
    occ = np.zeros((5, 7), bool)
    occ[:, 2] = True  # wall: left pocket 5x2 = 10 cells, right 5x4 = 20 cells
    return world_from_obstacles(g, boxes=np.array([[2.5, 2.5, 0.4, 3.0]])), occ


def test_largest_region_is_4_connected() -> None:
    occ = np.array([[0, 1], [1, 0]], bool)  # diagonal free cells are not connected
    assert np.count_nonzero(largest_free_region(occ)) == 1
    assert not largest_free_region(np.ones((3, 3), bool)).any()


def test_check_start_errors_name_start() -> None:
    world, occ = _two_pockets()
    assert np.array_equal(world.occupied, occ)
    check_start(world, (2, 5))
    for cell in [(-1, 0), (0, 7), (5, 0), (2, 2), (2, 0)]:  # outside, obstacle, small pocket
        with pytest.raises(WorldError) as err:
            check_start(world, cell)
        assert err.value.field == "start"
    with pytest.raises(WorldError) as err:
        random_start(world_from_obstacles(GridSpec(2, 2), boxes=np.array([[1, 1, 2, 2]])),
                     np.random.default_rng(0))
    assert err.value.field == "start"


def test_unplaceable_obstacles_name_obstacles() -> None:
    cfg = WorldConfig(rows=10, cols=10, circles=5000, max_tries=3)
    with pytest.raises(WorldError) as err:
        generate_world(np.random.default_rng(0), cfg)
    assert err.value.field == "obstacles"
    assert isinstance(err.value, ValueError)


@pytest.mark.parametrize(
    "kw, field",
    [(dict(rows=0), "size"), (dict(circles=-1), "obstacles"), (dict(radius=(2.0, 1.0)), "radius"),
     (dict(margin=-0.1), "margin"), (dict(resolution=0.0), "resolution")],
)
def test_invalid_config_names_field(kw, field) -> None:
    with pytest.raises(WorldError) as err:
        generate_world(np.random.default_rng(0), WorldConfig(**kw))
    assert err.value.field == field


def test_random_start_with_a_footprint_leaves_the_body_clear():
    from trailblaze.policy.mapping.worlds import footprint_clear, footprint_clear_many

    grid = GridSpec(20, 20)
    circles = np.array([[5.5, 5.5, 1.3], [12.0, 14.0, 2.0], [15.2, 4.7, 0.8]])
    boxes = np.array([[3.0, 15.0, 1.0, 2.0]])
    world = world_from_obstacles(grid, circles=circles, boxes=boxes)
    half = (0.40, 0.22)
    starts = set()
    for seed in range(60):
        i, j = random_start(world, np.random.default_rng(seed), half)
        assert world.free[i, j]
        assert footprint_clear(world, grid.cell_center(i, j), half)
        starts.add((i, j))
    assert len(starts) > 20
    # The check itself: a box just touching a circle or a box counts as a hit.
    assert not footprint_clear(world, (5.5 + 1.3 + 0.39, 5.5), half)
    assert footprint_clear(world, (5.5 + 1.3 + 0.41, 5.5), half)
    assert not footprint_clear(world, (3.0, 15.0 - 2.0 - 0.21), half)
    assert footprint_clear_many(world, np.array([[9.5, 9.5], [5.5, 5.5]]), half).tolist() == [
        True, False]


def test_random_start_keeps_a_first_draw_that_fits():
    world = world_from_obstacles(GridSpec(10, 10), circles=np.array([[2.0, 2.0, 1.0]]))
    for seed in range(20):
        plain = random_start(world, np.random.default_rng(seed))
        fitted = random_start(world, np.random.default_rng(seed), (0.4, 0.22))
        from trailblaze.policy.mapping.worlds import footprint_clear

        if footprint_clear(world, world.grid.cell_center(*plain), (0.4, 0.22)):
            assert fitted == plain


def test_random_start_refuses_when_the_body_fits_nowhere():
    world = world_from_obstacles(GridSpec(3, 3), circles=np.array([[1.5, 1.5, 0.3]]))
    with pytest.raises(WorldError, match="footprint"):
        random_start(world, np.random.default_rng(0), (2.0, 2.0))
