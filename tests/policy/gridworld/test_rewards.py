"""The paper's eight reward formulations (policy.gridworld.rewards) on hand-built step outcomes."""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trailblaze.policy.gridworld.rewards import (
    REWARDS,
    RewardConfig,
    StepOutcome,
    reward,
    reward_terms,
)

BASE = StepOutcome(intervened=False, coverage=0.5, target_coverage=0.98, n_discovered=0,
                   potential_prev=2.0, potential=3.5, frontiers_prev=5, frontiers=4)
R0, RU, REXP = -0.5, -1.0, 100.0


def r(name, **kw):
    return reward(RewardConfig(name), replace(BASE, **kw))


# (name, outcome overrides, expected reward)
CASES = [
    # e: no step term at all.
    ("sge", {}, 0.0), ("fe", {}, 0.0), ("sge", dict(n_discovered=7), 0.0),
    # d: n_d, zero when nothing new.
    ("sgd", dict(n_discovered=7), 7.0), ("fd", dict(n_discovered=7), 7.0), ("sgd", {}, 0.0),
    # pe: n_d, else the no-progress penalty.
    ("sgpe", dict(n_discovered=3), 3.0), ("sgpe", {}, R0), ("fpe", {}, R0),
    # a: n_d; else the potential change Phi_t - Phi_{t-1} with > 1 frontier before and after.
    ("sga", dict(n_discovered=3), 3.0), ("sga", {}, 1.5), ("fa", {}, 1.5),
    ("sga", dict(potential=1.0), -1.0),
    ("sga", dict(frontiers=1), R0), ("sga", dict(frontiers_prev=1), R0),
    ("fa", dict(frontiers=0), R0),
    ("sga", dict(frontiers_prev=2, frontiers=2), 1.5),
    # reaching rho* pays r_exp (the boundary included).
    *[(n, dict(coverage=0.98, n_discovered=9), REXP) for n in REWARDS],
    # safety gate: intervention costs r_unsafe in sg*, even at rho*; free variants ignore it.
    *[(n, dict(intervened=True, n_discovered=9), RU) for n in ("sge", "sgd", "sgpe", "sga")],
    *[(n, dict(intervened=True, coverage=0.99), RU) for n in ("sge", "sgd", "sgpe", "sga")],
    ("fe", dict(intervened=True), 0.0), ("fd", dict(intervened=True, n_discovered=4), 4.0),
    ("fpe", dict(intervened=True), R0), ("fa", dict(intervened=True), 1.5),
    *[(n, dict(intervened=True, coverage=0.99), REXP) for n in ("fe", "fd", "fpe", "fa")],
]


@pytest.mark.parametrize("name, kw, want", CASES)
def test_reward_by_hand(name, kw, want) -> None:
    assert r(name, **kw) == pytest.approx(want)


def test_literal_potential_flips_the_sign() -> None:
    for name in ("sga", "fa"):
        lit = RewardConfig(name, literal_potential=True)
        assert reward(lit, BASE) == pytest.approx(-1.5)
        assert reward(RewardConfig(name), BASE) == pytest.approx(1.5)
        # Only the potential term changes.
        assert reward(lit, replace(BASE, n_discovered=2)) == 2.0
        assert reward(lit, replace(BASE, frontiers=1)) == R0
    assert reward(RewardConfig("sgpe", literal_potential=True), BASE) == R0


def test_unknown_reward_rejected() -> None:
    with pytest.raises(ValueError):
        RewardConfig("sgx")
    assert sorted(REWARDS) == sorted(["sge", "sgd", "sgpe", "sga", "fe", "fd", "fpe", "fa"])


outcomes = st.builds(
    StepOutcome,
    intervened=st.booleans(),
    coverage=st.floats(0, 1),
    target_coverage=st.sampled_from([0.9, 0.98, 1.0]),
    n_discovered=st.integers(0, 50),
    potential_prev=st.floats(0, 50),
    potential=st.floats(0, 50),
    frontiers_prev=st.integers(0, 5),
    frontiers=st.integers(0, 5),
)


@settings(max_examples=200, deadline=None)
@given(o=outcomes, name=st.sampled_from(REWARDS), literal=st.booleans())
def test_terms_sum_to_reward_exactly_one_nonzero(o, name, literal) -> None:
    cfg = RewardConfig(name, literal_potential=literal)
    terms = reward_terms(cfg, o)
    assert set(terms) == {"reward_unsafe", "reward_exp", "reward_step"}
    assert sum(terms.values()) == reward(cfg, o)
    assert sum(v != 0 for v in terms.values()) <= 1
    # Only the step term may legitimately be zero (e rewards, n_d = 0 for d, Phi unchanged).
    if terms["reward_step"] == 0:
        gate = terms["reward_unsafe"] != 0 or terms["reward_exp"] != 0
        assert gate or cfg.kind in ("e", "d", "a")
    if not cfg.safety_gated:
        assert terms["reward_unsafe"] == 0.0
    if cfg.safety_gated and o.intervened:
        assert terms["reward_unsafe"] == cfg.r_unsafe
    elif o.coverage >= o.target_coverage:
        assert terms["reward_exp"] == cfg.r_exp


def test_time_reward_is_minus_one_per_step_below_the_target() -> None:
    """``time`` pays -1 whatever the step did (gain, potential, intervention) until a step
    reaches rho*, which pays 0: the return is minus the steps to the target."""
    for kw in ({}, dict(n_discovered=9), dict(intervened=True), dict(potential=9.0)):
        assert r("time", **kw) == -1.0
    assert r("time", coverage=0.98) == 0.0
    assert r("time", coverage=0.95, target_coverage=0.95, intervened=True) == 0.0
    assert sum(reward_terms(RewardConfig("time"), BASE).values()) == -1.0
    with pytest.raises(ValueError, match="time"):
        RewardConfig("tim")
