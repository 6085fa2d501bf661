"""Property-based fuzzing: the scenario loader and the grid functions on hostile inputs.

The loader must give a Scenario or a one-line InputError for anything, never another
exception; the grid functions keep their invariants at extreme sizes, origins and ranges.
``N_EXAMPLES`` (the sum of max_examples) is quoted in docs/RELIABILITY.md.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from trailblaze.policy.mapping.frontiers import frontier_mask
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN, GridSpec
from trailblaze.policy.mapping.occupancy import OccupancyMap, Scan
from trailblaze.policy.mapping.worlds import rasterize
from trailblaze.sim.errors import InputError
from trailblaze.sim.scenario.loading import Scenario, load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = {"dicts": 200, "mutations": 300, "text": 300, "grid": 200, "rasterize": 150,
            "integrate": 150, "frontier": 150}
N_EXAMPLES = sum(EXAMPLES.values())


def _settings(key: str) -> settings:
    return settings(max_examples=EXAMPLES[key], deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


# ---------------------------------------------------------------------------- scenario loader
FIELDS = ["name", "seed", "arena", "robot", "start", "explorer", "locomotion", "limits",
          "recording", "size_m", "cell_size_m", "obstacles", "cylinders", "boxes", "explicit",
          "walls", "count", "radius_m", "height_m", "half_extent_m", "shape", "center_m",
          "lidar", "beams", "range_m", "mount_height_m", "checkpoint", "greedy",
          "target_coverage", "max_decisions", "max_sim_time_s", "move_timeout_s", "path",
          "body_pose_rate_hz", "min_free_fraction", "enabled", "thickness_m", "model"]
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.sampled_from(["random", "go1", "sga", "frontier", "planar", "legged", "cylinder", "box",
                     "quick", "1e400", "-0", ".nan", "~"]),
)
keys = st.one_of(st.sampled_from(FIELDS), st.text(max_size=8), st.integers(-3, 3))
values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(keys, inner, max_size=5)),
    max_leaves=25,
)
VALID = yaml.safe_load((ROOT / "scenarios" / "quick.yaml").read_text())


def _loads_cleanly(call: Any, file: str) -> Scenario | None:
    """Run the loader: a Scenario, or an InputError with one line naming the file."""
    try:
        out = call()
    except InputError as err:
        msg = str(err)
        assert "\n" not in msg and msg.startswith(file), msg
        return None
    assert isinstance(out, Scenario)
    return out


@_settings("dicts")
@given(data=st.dictionaries(keys, values, max_size=8))
def test_random_dicts_give_scenario_or_input_error(data: dict) -> None:
    _loads_cleanly(lambda: parse_scenario(data, "fuzz.yaml"), "fuzz.yaml")


def _paths(d: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix]
    if isinstance(d, dict):
        for k, v in d.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(d, list):
        for k, v in enumerate(d):
            out += _paths(v, (*prefix, k))
    return out


PATHS = _paths(VALID)[1:]


@_settings("mutations")
@given(where=st.sampled_from(PATHS), value=values, delete=st.booleans())
def test_mutated_valid_scenario(where: tuple, value: Any, delete: bool) -> None:
    """One field of a valid scenario replaced (or deleted): still Scenario or InputError."""
    import copy

    data = copy.deepcopy(VALID)
    cur = data
    for k in where[:-1]:
        cur = cur[k]
    if delete and isinstance(cur, dict):
        del cur[where[-1]]
    else:
        cur[where[-1]] = value
    s = _loads_cleanly(lambda: parse_scenario(data, "mut.yaml"), "mut.yaml")
    if s is not None:  # whatever validated is self-consistent
        rows, cols = s.arena.shape
        assert rows * cols >= 1 and 0 < s.limits.target_coverage <= 1
        assert s.start == "random" or (s.start[0] < rows and s.start[1] < cols)


_TMP = Path(tempfile.mkdtemp(prefix="trailblaze-fuzz-"))
yaml_chars = st.sampled_from(list("abc:-[]{},&*!|>'\"#%@` \t\n0123456789.e+~?\\"))


@_settings("text")
@given(text=st.one_of(st.text(max_size=200), st.text(yaml_chars, max_size=200),
                      st.binary(max_size=200)),
       prefix=st.sampled_from(["", "name: fz\n", (ROOT / "scenarios" / "quick.yaml").read_text()]))
def test_random_text_files(text: str | bytes, prefix: str) -> None:
    p = _TMP / "fz.yaml"
    if isinstance(text, bytes):
        p.write_bytes(prefix.encode() + text)
    else:
        p.write_text(prefix + text, encoding="utf-8", errors="surrogatepass")
    _loads_cleanly(lambda: load_scenario(p), str(p))


# ---------------------------------------------------------------------------- grid functions
finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
grids = st.builds(GridSpec, rows=st.integers(1, 60), cols=st.integers(1, 60),
                  resolution=st.floats(1e-3, 1e3), origin=st.tuples(finite, finite))


@_settings("grid")
@given(g=grids, data=st.data())
def test_grid_round_trips_at_extreme_scales(g: GridSpec, data: st.DataObject) -> None:
    i = data.draw(st.integers(-5, g.rows + 5))
    j = data.draw(st.integers(-5, g.cols + 5))
    assert tuple(g.world_to_cell(g.cell_center(i, j))) == (i, j)
    assert bool(g.contains(i, j)) == (0 <= i < g.rows and 0 <= j < g.cols)
    # Any point lies in the cell whose centre is within half a cell of it (fp slack).
    u = data.draw(st.floats(-3, 3))
    v = data.draw(st.floats(-3, 3))
    p = np.array([g.origin[0] + u * g.cols * g.resolution,
                  g.origin[1] + v * g.rows * g.resolution])
    c = g.cell_center(*g.world_to_cell(p))
    slack = 1e-9 * (abs(p).max() + g.resolution)
    assert np.all(np.abs(c - p) <= g.resolution / 2 + slack)


obstacle_xy = st.floats(-20, 40, allow_nan=False)


@_settings("rasterize")
@given(g=st.builds(GridSpec, rows=st.integers(1, 25), cols=st.integers(1, 25),
                   resolution=st.sampled_from([0.1, 0.5, 1.0, 1.3, 4.0])),
       circles=st.lists(st.tuples(obstacle_xy, obstacle_xy, st.floats(0, 30)), max_size=6),
       boxes=st.lists(st.tuples(obstacle_xy, obstacle_xy, st.floats(0, 20), st.floats(0, 20)),
                      max_size=6),
       margin=st.floats(0, 2))
def test_rasterize_is_the_centre_rule(g: GridSpec, circles: list, boxes: list,
                                      margin: float) -> None:
    c = np.array(circles, dtype=float).reshape(-1, 3)
    b = np.array(boxes, dtype=float).reshape(-1, 4)
    occ = rasterize(g, c, b, margin)
    assert occ.shape == g.shape and occ.dtype == bool
    xy = g.centers()
    want = np.zeros(g.shape, dtype=bool)
    for cx, cy, r in c:
        d2 = (xy[..., 0] - cx) ** 2 + (xy[..., 1] - cy) ** 2
        want |= d2 <= (r + margin) ** 2 + 1e-9
    for cx, cy, hx, hy in b:
        want |= (np.abs(xy[..., 0] - cx) <= hx + margin + 1e-9) & (
            np.abs(xy[..., 1] - cy) <= hy + margin + 1e-9)
    assert np.array_equal(occ, want)
    # Union of obstacle sets = union of their rasters; a larger margin never frees a cell.
    assert np.array_equal(occ, rasterize(g, c, np.zeros((0, 4)), margin)
                          | rasterize(g, np.zeros((0, 3)), b, margin))
    assert not np.any(occ & ~rasterize(g, c, b, margin + 0.5))


@_settings("integrate")
@given(g=st.builds(GridSpec, rows=st.integers(1, 30), cols=st.integers(1, 30),
                   resolution=st.sampled_from([0.25, 0.5, 1.0, 2.0])),
       data=st.data(), max_range=st.floats(0.05, 12), n_beams=st.integers(1, 200),
       n_scans=st.integers(1, 4))
def test_integrate_invariants(g: GridSpec, data: st.DataObject, max_range: float,
                              n_beams: int, n_scans: int) -> None:
    m = OccupancyMap(g, max_range_hint=data.draw(st.floats(0.1, 20)))
    w, h = g.size_m
    for _ in range(n_scans):
        origin = np.array([data.draw(st.floats(-w, 2 * w)), data.draw(st.floats(-h, 2 * h))])
        angles = np.array(data.draw(st.lists(st.floats(-10, 10), min_size=n_beams,
                                             max_size=n_beams)))
        ranges = np.array(data.draw(st.lists(st.floats(0, 3 * max_range), min_size=n_beams,
                                             max_size=n_beams)))
        before = m.state.copy()
        n_new = m.integrate(Scan(origin, angles, ranges, max_range))
        after = m.state
        assert set(np.unique(after).tolist()) <= {int(UNKNOWN), int(FREE), int(OCCUPIED)}
        assert not np.any((before != UNKNOWN) & (after == UNKNOWN)), "knowledge is never lost"
        assert not np.any((before == FREE) & (after != FREE)), "free evidence wins"
        assert n_new == int(np.count_nonzero(before == UNKNOWN) - np.count_nonzero(
            after == UNKNOWN))
        # Free cells are within range of the scan origin (their centres are).
        ii, jj = np.nonzero((after == FREE) & (before != FREE))
        d = np.hypot(*(g.cell_center(ii, jj) - origin).T) if len(ii) else np.zeros(0)
        assert np.all(d <= max_range + 1e-9)
        assert m.integrate(Scan(origin, angles, ranges, max_range)) == 0, "idempotent"


@_settings("frontier")
@given(rows=st.integers(1, 30), cols=st.integers(1, 30), data=st.data())
def test_frontier_mask_invariants(rows: int, cols: int, data: st.DataObject) -> None:
    values = data.draw(st.lists(st.sampled_from([-1, 0, 1]), min_size=rows * cols,
                                max_size=rows * cols))
    state = np.array(values, dtype=np.int8).reshape(rows, cols)
    f = frontier_mask(state)
    assert f.shape == state.shape and not np.any(f & (state != FREE))
    pad = np.pad(state == UNKNOWN, 1)
    for i, j in zip(*np.nonzero(state == FREE), strict=True):
        assert f[i, j] == bool(pad[i : i + 3, j : j + 3].any())
    if not np.any(state == UNKNOWN):
        assert not f.any()
    i0 = data.draw(st.integers(0, rows - 1))
    j0 = data.draw(st.integers(0, cols - 1))
    i1 = data.draw(st.integers(i0 + 1, rows))
    j1 = data.draw(st.integers(j0 + 1, cols))
    part = frontier_mask(state[i0:i1, j0:j1], state, (i0, j0))
    assert np.array_equal(part, f[i0:i1, j0:j1])
