"""Grid geometry: the one world <-> cell conversion and its round trip (policy.mapping.grid)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN, GridSpec

SETTINGS = settings(max_examples=60, deadline=None)

specs = st.builds(
    GridSpec,
    rows=st.integers(1, 40),
    cols=st.integers(1, 40),
    resolution=st.sampled_from([1.0, 0.5, 0.25, 0.1, 0.3, 2.0, 1.7]),
    origin=st.tuples(
        st.floats(-50, 50, allow_nan=False, allow_infinity=False),
        st.floats(-50, 50, allow_nan=False, allow_infinity=False),
    ),
)


@SETTINGS
@given(spec=specs, data=st.data())
def test_cell_center_round_trip(spec: GridSpec, data) -> None:
    i = data.draw(st.integers(0, spec.rows - 1))
    j = data.draw(st.integers(0, spec.cols - 1))
    c = spec.cell_center(i, j)
    assert tuple(spec.world_to_cell(c)) == (i, j)


@SETTINGS
@given(spec=specs)
def test_round_trip_every_cell_vectorized(spec: GridSpec) -> None:
    ij = spec.world_to_cell(spec.centers())
    ii, jj = np.meshgrid(np.arange(spec.rows), np.arange(spec.cols), indexing="ij")
    assert np.array_equal(ij[..., 0], ii)
    assert np.array_equal(ij[..., 1], jj)


@SETTINGS
@given(
    spec=specs,
    data=st.data(),
    u=st.floats(0.01, 0.99),
    v=st.floats(0.01, 0.99),
)
def test_points_inside_a_cell_map_to_it(spec: GridSpec, data, u: float, v: float) -> None:
    i = data.draw(st.integers(0, spec.rows - 1))
    j = data.draw(st.integers(0, spec.cols - 1))
    x = spec.origin[0] + (j + u) * spec.resolution
    y = spec.origin[1] + (i + v) * spec.resolution
    assert tuple(spec.world_to_cell(np.array([x, y]))) == (i, j)


def test_row_grows_with_y_column_with_x() -> None:
    g = GridSpec(4, 6, 0.5, (10.0, -3.0))
    assert np.allclose(g.cell_center(0, 0), (10.25, -2.75))
    assert np.allclose(g.cell_center(1, 0) - g.cell_center(0, 0), (0.0, 0.5))
    assert np.allclose(g.cell_center(0, 1) - g.cell_center(0, 0), (0.5, 0.0))
    assert g.size_m == (3.0, 2.0)
    # The lower-left corner belongs to cell (0, 0), points just below/left are outside.
    assert tuple(g.world_to_cell(np.array([10.0, -3.0]))) == (0, 0)
    assert tuple(g.world_to_cell(np.array([9.999, -3.0]))) == (0, -1)
    assert tuple(g.world_to_cell(np.array([10.0, -3.001]))) == (-1, 0)
    assert not g.contains(-1, 0) and not g.contains(0, 6) and g.contains(3, 5)


def test_states_and_bad_specs() -> None:
    assert (UNKNOWN, FREE, OCCUPIED) == (-1, 0, 1)
    for bad in (dict(rows=0, cols=3), dict(rows=3, cols=0), dict(rows=2, cols=2, resolution=0.0),
                dict(rows=2, cols=2, resolution=-1.0)):
        with pytest.raises(ValueError):
            GridSpec(**bad)
