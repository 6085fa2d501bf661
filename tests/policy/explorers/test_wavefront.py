"""The compiled wavefront (policy.explorers.wavefront) gives bfs_distance's numpy array."""

from __future__ import annotations

import numpy as np
import pytest

from trailblaze.policy.explorers import wavefront as W
from trailblaze.policy.explorers.classical import bfs_distance


def _both(monkeypatch, *args):
    out = []
    for enabled in (True, False):
        monkeypatch.setattr(W, "ENABLED", enabled)
        out.append(bfs_distance(*args))
    return out


@pytest.mark.parametrize("seed", range(12))
def test_the_kernel_equals_the_numpy_wavefront_on_random_maps(monkeypatch, seed) -> None:
    rng = np.random.default_rng(seed)
    rows, cols = rng.integers(3, 40, size=2)
    free = rng.random((rows, cols)) < rng.uniform(0.4, 0.9)
    goal = rng.random((rows, cols)) < rng.uniform(0.0, 0.05)
    cell = (int(rng.integers(rows)), int(rng.integers(cols)))
    edges = (rng.random((rows, cols)) < 0.2, rng.random((rows, cols)) < 0.2)
    for stop in (None, cell):
        for e in (None, edges):
            fast, ref = _both(monkeypatch, free, goal, stop, e)
            assert fast.dtype == ref.dtype == np.int32
            assert np.array_equal(fast, ref), (stop is None, e is None)
    assert (ref >= 0).any() or not (goal & free).any()


def test_the_kernel_equals_the_numpy_wavefront_along_an_episode(monkeypatch) -> None:
    """The maps and goals a planner really meets: a utility episode of the nominal grid
    world, every frontier mask and the agent's cell as the stop."""
    from trailblaze.policy.explorers.utility import UtilityFrontierExplorer
    from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
    from trailblaze.policy.mapping.grid import FREE

    env = GridExploreEnv(GridEnvConfig())
    env.reset(seed=3)
    explorer = UtilityFrontierExplorer()
    checked = 0
    for _ in range(150):
        view = env.view()
        ctx = view.context
        if ctx.frontier.any():
            for stop in (None, view.cell):
                fast, ref = _both(monkeypatch, ctx.state == FREE, ctx.frontier, stop,
                                  view.edges)
                assert np.array_equal(fast, ref)
            checked += 1
        monkeypatch.setattr(W, "ENABLED", True)
        _, _, done, trunc, _ = env.step(explorer.act(view))
        if done or trunc:
            break
    assert checked > 50
