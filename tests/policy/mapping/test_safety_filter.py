"""The safety filter sigma: feasible moves and the closest-feasible substitute."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trailblaze.policy.mapping.actions import ACTIONS, COSINE, NULL_ACTION, action_index
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN
from trailblaze.policy.mapping.safety_filter import feasible_actions, filter_action, safety_filter

SETTINGS = settings(max_examples=150, deadline=None)


def cos(a: int, b: int) -> float:
    u, v = ACTIONS[a].astype(float), ACTIONS[b].astype(float)
    return float(u @ v / (np.linalg.norm(u) * np.linalg.norm(v)))


def brute_feasible(state, cell):
    rows, cols = state.shape

    def ok(i, j):
        return 0 <= i < rows and 0 <= j < cols and state[i, j] == FREE

    i, j = cell
    out = np.zeros(9, bool)
    for a, (di, dj) in enumerate(ACTIONS):
        if a == NULL_ACTION:
            out[a] = True
        elif di and dj:
            out[a] = ok(i + di, j + dj) and (ok(i + di, j) or ok(i, j + dj))
        else:
            out[a] = ok(i + di, j + dj)
    return out


@st.composite
def map_and_cell(draw):
    rows = draw(st.integers(1, 6))
    cols = draw(st.integers(1, 6))
    vals = draw(st.lists(st.sampled_from([UNKNOWN, FREE, OCCUPIED, FREE]),
                         min_size=rows * cols, max_size=rows * cols))
    state = np.array(vals, np.int8).reshape(rows, cols)
    cell = (draw(st.integers(0, rows - 1)), draw(st.integers(0, cols - 1)))
    state[cell] = FREE  # the agent stands on a cell it has scanned: known free
    return state, cell


masks = st.lists(st.booleans(), min_size=9, max_size=9).map(lambda v: np.array(v, bool))


def test_action_indices() -> None:
    for a, (di, dj) in enumerate(ACTIONS):
        assert a == 3 * (di + 1) + (dj + 1) == action_index(int(di), int(dj))
    assert tuple(ACTIONS[NULL_ACTION]) == (0, 0) and NULL_ACTION == 4
    with pytest.raises(ValueError):
        action_index(2, 0)
    for a in range(9):
        for b in range(9):
            if NULL_ACTION in (a, b):
                assert COSINE[a, b] == -np.inf
            else:
                assert COSINE[a, b] == pytest.approx(cos(a, b))


@SETTINGS
@given(m=map_and_cell())
def test_feasible_actions_equal_brute_force(m) -> None:
    state, cell = m
    assert np.array_equal(feasible_actions(state, cell), brute_feasible(state, cell))


@SETTINGS
@given(m=map_and_cell(), a_pi=st.integers(0, 8))
def test_filter_never_returns_an_infeasible_move(m, a_pi) -> None:
    state, cell = m
    feas = brute_feasible(state, cell)
    a, intervened = safety_filter(state, cell, a_pi)
    assert feas[a]
    assert intervened == (a != a_pi)
    if feas[a_pi]:
        assert a == a_pi and not intervened
    if feas.sum() > 1:  # some non-null move is feasible: never stand still instead of a_pi
        assert a != NULL_ACTION or a_pi == NULL_ACTION
    # The move stays on known free ground and inside the map.
    i, j = cell[0] + ACTIONS[a][0], cell[1] + ACTIONS[a][1]
    assert 0 <= i < state.shape[0] and 0 <= j < state.shape[1] and state[i, j] == FREE


@SETTINGS
@given(feas=masks, a_pi=st.integers(0, 8))
def test_filter_is_argmax_cosine_ties_lowest_index(feas, a_pi) -> None:
    a = filter_action(a_pi, feas)
    if feas[a_pi]:
        assert a == a_pi
        return
    cands = [b for b in range(9) if feas[b] and b != NULL_ACTION]
    if not cands or a_pi == NULL_ACTION:
        assert a == NULL_ACTION
        return
    best = max(cos(a_pi, b) for b in cands)
    want = min(b for b in cands if np.isclose(cos(a_pi, b), best))
    assert a == want


def test_ties_and_fallbacks_by_hand() -> None:
    feas = np.ones(9, bool)
    feas[1] = False  # up blocked: both up-diagonals (0, 2) tie at cos 1/sqrt2 -> lowest, 0
    assert filter_action(1, feas) == 0
    feas[0] = False
    assert filter_action(1, feas) == 2
    feas[:] = False
    feas[NULL_ACTION] = True
    assert all(filter_action(a, feas) == NULL_ACTION for a in range(9))
    feas[7] = True  # only the opposite move is feasible: it still beats standing still
    assert filter_action(1, feas) == 7
    feas = np.zeros(9, bool)
    feas[[3, 5, NULL_ACTION]] = True  # up-right diagonal blocked, left and right feasible:
    assert filter_action(2, feas) == 5  # cos(2, 5) = 0.707 > cos(2, 3) = -0.707


def _free_block():
    return np.full((3, 3), FREE, np.int8)


def test_corner_rule_by_hand() -> None:
    centre = (1, 1)
    s = _free_block()
    assert feasible_actions(s, centre).all()
    # One orthogonal neighbour blocked: the diagonal past it is still allowed.
    s[0, 1] = OCCUPIED
    f = feasible_actions(s, centre)
    assert not f[1] and f[0] and f[2]
    # Both orthogonal neighbours of the up-left diagonal blocked: it would cut the corner.
    s[1, 0] = OCCUPIED
    f = feasible_actions(s, centre)
    assert not f[0] and f[2] and f[6] and f[8]
    # Unknown counts as blocked for the corner too.
    s = _free_block()
    s[0, 1] = UNKNOWN
    s[1, 2] = UNKNOWN
    f = feasible_actions(s, centre)
    assert not f[2] and f[0] and f[8]
    # Corner of the map: moves off the map are infeasible, the null move is always there.
    s = _free_block()
    f = feasible_actions(s, (0, 0))
    assert f.tolist() == [False, False, False, False, True, True, False, True, True]
    one = np.array([[OCCUPIED]], np.int8)
    assert feasible_actions(one, (0, 0)).tolist() == [False] * 4 + [True] + [False] * 4
    # From the map corner, (-1, -1) is off the map; (0, 1) and (1, 0) tie at -0.707 and beat
    # (1, 1) at -1: the lower index, 5, is taken.
    assert safety_filter(s, (0, 0), 0) == (5, True)
