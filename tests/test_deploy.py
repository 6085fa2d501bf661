"""``trailblaze.deploy``: the planner on a robot's ROS-style occupancy grid, without the
simulator: any explorer form picks a neighbouring known-free cell, a boxed-in robot gets the
null move, the resampling keeps its stated thresholds, and importing it pulls in no physics."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from trailblaze.deploy import Planner, obstacle_points, resample, to_occupancy_grid
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN

RES = 0.25
ORIGIN = (-3.0, -2.0)
ROOT = Path(__file__).resolve().parent.parent


def ros_map() -> np.ndarray:
    """A 12 x 10 m ROS grid (rows along +y from ORIGIN, -1 unknown, 0..100): a known free room
    x in [-2, 4), y in [0, 6) with a wall block at x in [2.5, 3), y in [1, 5), unknown beyond."""
    rows, cols = 40, 48  # 10 m along y, 12 m along x
    g = np.full((rows, cols), -1, dtype=np.int8)
    y = ORIGIN[1] + (np.arange(rows) + 0.5) * RES
    x = ORIGIN[0] + (np.arange(cols) + 0.5) * RES
    yy, xx = np.meshgrid(y, x, indexing="ij")
    g[(xx >= -2) & (xx < 4) & (yy >= 0) & (yy < 6)] = 3  # free, a little uncertain
    g[(xx >= 2.5) & (xx < 3) & (yy >= 1) & (yy < 5)] = 100
    return g


def value_at(g: np.ndarray, xy: tuple[float, float]) -> int:
    j = int(np.floor((xy[0] - ORIGIN[0]) / RES))
    i = int(np.floor((xy[1] - ORIGIN[1]) / RES))
    return int(g[i, j])


def assert_neighbouring_free(wp, g: np.ndarray, pose: tuple[float, float]) -> None:
    assert wp.move != 4 and wp.reason == ""
    assert max(abs(wp.x_m - pose[0]), abs(wp.y_m - pose[1])) == pytest.approx(1.0)  # one cell
    # The waypoint's whole 1 m cell is known free on the robot's own 0.25 m map.
    for dx in (-0.375, -0.125, 0.125, 0.375):
        for dy in (-0.375, -0.125, 0.125, 0.375):
            assert value_at(g, (wp.x_m + dx, wp.y_m + dy)) == 3


PLUGIN = textwrap.dedent("""
    import numpy as np

    class MyPolicy:
        def reset(self, rng):
            self.rng = rng

        def act(self, view):
            moves = [a for a in np.flatnonzero(view.feasible) if a != 4]
            return int(moves[self.rng.integers(len(moves))]) if moves else 4
""")


@pytest.fixture(scope="module")
def sga_onnx(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("onnx")
    from trailblaze.policy.model.checkpoints import load_checkpoint
    from trailblaze.policy.model.onnx_export import export_onnx
    from trailblaze.resources import CHECKPOINT_DIR

    ac, meta = load_checkpoint(CHECKPOINT_DIR / "sga.pt")
    out = tmp_path_factory.mktemp("deploy") / "sga.onnx"
    return export_onnx(ac, meta, CHECKPOINT_DIR / "sga.pt", out, "test")


@pytest.mark.parametrize("form", ["utility", "plugin", "onnx"])
def test_each_explorer_form_picks_a_neighbouring_free_cell(form: str, tmp_path: Path,
                                                           sga_onnx: Path) -> None:
    if form == "plugin":
        (tmp_path / "my_policy.py").write_text(PLUGIN, encoding="utf-8")
        spec = f"{tmp_path / 'my_policy.py'}:MyPolicy"
    else:
        spec = str(sga_onnx) if form == "onnx" else form
    g = ros_map()
    p = Planner(spec, greedy=True)
    p.reset(seed=0)
    pose = (0.5, 2.5)  # the centre of a 1 m planner cell (lattice through ORIGIN)
    wp = p.plan(g, resolution_m=RES, origin_xy_m=ORIGIN, pose_xy_m=pose)
    assert_neighbouring_free(wp, g, pose)
    assert wp.route_xy_m[-1] == (wp.x_m, wp.y_m) and wp.step == 0 and p.step == 1
    assert p.visits == {(4, 3): 1}  # the robot's lattice cell, counted once
    # The robot walks there; the planner keeps its own counts and steps.
    wp2 = p.plan(g, RES, ORIGIN, (wp.x_m, wp.y_m))
    assert wp2.step == 1 and sum(p.visits.values()) == 2


def test_observation_is_what_the_onnx_explorer_decides_on(sga_onnx: Path) -> None:
    ort = pytest.importorskip("onnxruntime")
    g = ros_map()
    p = Planner(str(sga_onnx), greedy=True)
    sess = ort.InferenceSession(str(sga_onnx), providers=["CPUExecutionProvider"])
    pose = (0.5, 2.5)
    for _ in range(3):  # a few decisions: visits and the map's frontiers change the inputs
        obs = p.observation(g, RES, ORIGIN, pose)
        logits = sess.run(["logits"], obs)[0].astype(np.float64)
        wp = p.plan(g, RES, ORIGIN, pose)
        e = np.exp(logits - logits.max())
        np.testing.assert_allclose(e / e.sum(), p.explorer.last_probs, atol=1e-12)
        np.testing.assert_array_equal(obs["action_mask"] > 0, p.context.feasible)
        assert wp.proposed == int(np.argmax(logits))
        pose = (wp.x_m, wp.y_m)


def test_boxed_in_gets_the_null_move_never_an_exception(tmp_path: Path, sga_onnx: Path) -> None:
    (tmp_path / "my_policy.py").write_text(PLUGIN, encoding="utf-8")
    g = ros_map()
    # Occupied ring around the 1 m cell at x in [0, 1), y in [2, 3).
    ring = np.zeros_like(g, dtype=bool)
    i0, j0 = int((2 - ORIGIN[1]) / RES), int((0 - ORIGIN[0]) / RES)
    ring[i0 - 1 : i0 + 5, j0 - 1 : j0 + 5] = True
    ring[i0 : i0 + 4, j0 : j0 + 4] = False
    g[ring] = 100
    for spec in ("utility", "frontier", "random", f"{tmp_path / 'my_policy.py'}:MyPolicy",
                 str(sga_onnx)):
        p = Planner(spec)
        wp = p.plan(g, RES, ORIGIN, (0.5, 2.5))
        assert wp.move == 4 and wp.reason == "boxed in"
        assert (wp.x_m, wp.y_m) == (0.5, 2.5) and wp.route_xy_m == ()
    # Outside the map: the null move at the pose itself.
    wp = Planner("utility").plan(g, RES, ORIGIN, (50.0, 50.0))
    assert wp.move == 4 and wp.reason == "pose outside the map"


def test_resample_thresholds_and_the_identity() -> None:
    g = np.array([[0, 24, 25, 64], [65, 100, -1, 0]], dtype=np.int8)
    state, spec = resample(g, 1.0, (2.0, -1.0), 1.0)  # equal cells: read cell for cell
    assert spec.origin == (2.0, -1.0) and spec.shape == (2, 4)
    np.testing.assert_array_equal(state, [[FREE, FREE, UNKNOWN, UNKNOWN],
                                          [OCCUPIED, OCCUPIED, UNKNOWN, FREE]])
    np.testing.assert_array_equal(to_occupancy_grid(state) >= 65, state == OCCUPIED)
    # 0.25 m -> 1 m: one occupied quarter-cell makes the cell occupied; free needs half.
    fine = np.full((4, 8), -1, dtype=np.int8)
    fine[:, :4] = 0
    fine[:2, 4:] = 0  # cell 1: exactly half free, half unknown -> free
    fine[3, 3] = 90  # cell 0: one occupied quarter-cell
    fine[0, :4] = np.where(np.arange(4) < 2, 0, -1)
    state, spec = resample(fine, 0.5, (0.0, 0.0), 2.0)
    assert spec.shape == (1, 2) and spec.resolution == 2.0
    assert state.tolist() == [[OCCUPIED, FREE]]
    fine[:2, 4:] = -1
    fine[0, 4] = 0
    assert resample(fine, 0.5, (0.0, 0.0), 2.0)[0].tolist() == [[OCCUPIED, UNKNOWN]]
    # A lattice anchored elsewhere covers the whole map.
    state, spec = resample(fine, 0.5, (0.3, 0.0), 2.0, anchor_xy_m=(0.0, 0.0))
    assert spec.origin == (0.0, 0.0) and spec.shape == (1, 3)
    # Every occupied cell stands in the body checks with its centre, corners and edges.
    pts = obstacle_points(g, 1.0, (2.0, -1.0))
    assert len(pts) == 15 and pts.min(axis=0).tolist() == [2.0, 0.0]


def test_from_scenario_takes_cell_range_footprint(quick_path: Path) -> None:
    p = Planner.from_scenario(quick_path)
    assert (p.cell_m, p.lidar_range_m, p.footprint_m) == (1.0, 3.0, (0.45, 0.22))
    assert p.name == "tour"  # quick's explorer, the default
    q = Planner.from_scenario(quick_path, explorer="frontier", footprint_m=(0.0, 0.0))
    assert q.name == "frontier" and q.footprint_m == (0.0, 0.0)


def test_importing_the_planner_pulls_in_no_physics() -> None:
    code = ("import sys; from trailblaze.deploy import Planner; p = Planner('utility'); "
            "bad = [m for m in ('mujoco', 'rerun', 'dm_control', 'torch') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
