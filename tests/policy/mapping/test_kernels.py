"""The numba kernels of the exploring step give the numpy reference paths' bits on real episodes."""

from __future__ import annotations

import numpy as np
import pytest

from trailblaze.policy.explorers.classical import FrontierExplorer
from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
from trailblaze.policy.mapping import kernels
from trailblaze.policy.mapping.actions import NULL_ACTION


def _walk(kind: str, seed: int, enabled: bool, monkeypatch: pytest.MonkeyPatch,
          cap: int = 256) -> list:
    """Every observation, reward, info and map of a frontier-following episode."""
    monkeypatch.setattr(kernels, "ENABLED", enabled)
    env = GridExploreEnv(GridEnvConfig(observation=kind, terminate_on_coverage=False,
                                      max_frontiers=cap))
    ex = FrontierExplorer()
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, info, env.map._state.copy(), env.map._free.copy(), env.map._hit.copy(),
            env.view().context.potential())]
    for _ in range(400):
        a = ex.act(env.view())
        if a == NULL_ACTION:
            break
        obs, r, _, _, info = env.step(a)
        ctx = env.view().context
        out.append((obs, r, info, env.map._state.copy(), env.map._free.copy(),
                    env.map._hit.copy(), ctx.potential(), ctx.frontier_cells.copy(),
                    ctx.frontier_counts.copy()))
    return out


def _same(a: object, b: object) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return type(a) is type(b) and a == b


@pytest.mark.parametrize(("kind", "seed", "cap"),
                         [("paper", 3, 256), ("paper", 5, 12), ("trailblaze", 11, 256)])
def test_kernels_equal_numpy_reference(kind: str, seed: int, cap: int,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """cap 12: more frontiers than the padded graph holds (the nearest kept)."""
    ref = _walk(kind, seed, False, monkeypatch, cap)
    fast = _walk(kind, seed, True, monkeypatch, cap)
    assert len(ref) == len(fast) > 100, "the walk should explore for many steps"
    assert sum(step[2]["n_discovered"] > 0 for step in ref) > 50, "and scan on many of them"
    for t, (a, b) in enumerate(zip(ref, fast, strict=True)):
        assert _same(a, b), f"step {t} differs"


def test_route_clear_kernel_answers_as_the_numpy_reference(monkeypatch: pytest.MonkeyPatch
                                                           ) -> None:
    """The body-clearance route check (``clearance._route_clear``) with and without the
    kernel, on random hit sets around random cells, hits on the box borders included (the
    comparisons are strict), axial and diagonal routes, the standing-box exemption."""
    from trailblaze.policy.mapping import clearance
    from trailblaze.policy.mapping.grid import GridSpec

    class _Map:  # what _route_clear reads of an OccupancyMap
        grid = GridSpec(rows=20, cols=20, resolution=0.5, origin=(-1.0, 2.0))
        footprint = (0.45, 0.22)

    rng = np.random.default_rng(7)
    answers = {True: [], False: []}
    routes = [[(0, 1)], [(1, 0)], [(0, -1)], [(-1, 0)], [(1, 0), (1, 1)], [(0, -1), (-1, -1)]]
    cases = []
    for _ in range(400):
        cell = (int(rng.integers(2, 18)), int(rng.integers(2, 18)))
        c = _Map.grid.cell_center(*cell)
        pts = c + rng.uniform(-1.2, 1.2, size=(int(rng.integers(0, 12)), 2))
        if len(pts) and rng.random() < 0.5:  # some points exactly on a box border
            pts[0] = c + (0.45 * rng.choice([-1, 1]), rng.uniform(-0.2, 0.2))
        rel = routes[int(rng.integers(len(routes)))]
        cases.append((pts, cell, [(cell[0] + di, cell[1] + dj) for di, dj in rel]))
    for enabled in (True, False):
        monkeypatch.setattr(kernels, "ENABLED", enabled)
        answers[enabled] = [clearance._route_clear(_Map(), p, c, r) for p, c, r in cases]
    assert answers[True] == answers[False]
    assert 50 < sum(answers[True]) < 350  # both answers are common
