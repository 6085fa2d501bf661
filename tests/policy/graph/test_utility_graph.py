"""The ``trailblaze-v2`` observation: the utility field and its features."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from trailblaze.policy.explorers.utility import UtilityFrontierExplorer
from trailblaze.policy.graph.builders import graph_builder
from trailblaze.policy.graph.extended import N_FEATURES as V1
from trailblaze.policy.graph.extended import free_graph
from trailblaze.policy.graph.gain_clusters import N_FEATURES, utility_field
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.0, 1.0))
def test_utility_field_is_the_min_over_targets(seed: int, lam: float) -> None:
    rng = np.random.default_rng(seed)
    state = rng.choice(np.array([UNKNOWN, FREE, OCCUPIED], np.int8), (9, 11), p=[0.2, 0.6, 0.2])
    free_flat = np.flatnonzero(state.ravel() == FREE)
    if len(free_flat) == 0:
        return
    targets = rng.choice(free_flat, size=min(4, len(free_flat)), replace=False)
    gain = rng.integers(0, 40, len(targets)).astype(float)
    graph = free_graph(state)
    got = utility_field(graph, targets, gain, lam)
    d = dijkstra(graph, directed=True, indices=targets, unweighted=True)  # (T, cells)
    want = (d - lam * gain[:, None]).min(axis=0)
    np.testing.assert_allclose(got, want, atol=1e-9)


def test_the_utility_move_has_the_lowest_delta_on_a_real_episode() -> None:
    env = GridExploreEnv(observation="trailblaze-v2", terminate_on_coverage=False, max_steps=200)
    obs, _ = env.reset(seed=11)
    assert obs["x"].shape[1] == N_FEATURES == V1 + 5
    teacher = UtilityFrontierExplorer()
    for _ in range(120):
        a = teacher.act(env.view())
        delta = obs["x"][:9, V1 + 1]
        assert delta[a] == delta.min()
        assert np.all((obs["x"] >= 0) & (obs["x"] <= 1))
        obs, *_ = env.step(a)


def test_v1_columns_are_the_trailblaze_observation() -> None:
    env = GridExploreEnv(observation="trailblaze-v2", terminate_on_coverage=False, max_steps=50)
    env.reset(seed=4)
    for a in (5, 5, 7, 7, 1):
        env.step(a)
    ep = env._episode
    v2 = env.builder.build(ep.context, ep.visits)
    v1 = graph_builder("trailblaze").build(ep.context, ep.visits)
    np.testing.assert_array_equal(v2["x"][:, :V1], v1["x"])
    for key in ("edge_index", "edge_attr", "node_mask", "edge_mask", "action_mask"):
        np.testing.assert_array_equal(v2[key], v1[key])
