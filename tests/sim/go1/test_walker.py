"""Closed-loop tests of the trot controller and the Walker waypoint follower (real physics)."""

from __future__ import annotations

import math
import warnings

import mujoco
import numpy as np
import pytest

from trailblaze.sim.go1.model import RobotMode, flat_world_spec, place_robot
from trailblaze.sim.go1.walker import MoveResult, Walker, WalkerConfig

NEIGHBOURS = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]


def _setup(
    mode: RobotMode = "legged", prefix: str = ""
) -> tuple[mujoco.MjModel, mujoco.MjData, Walker]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MuJoCo warns about an empty attach prefix
        model = flat_world_spec(mode, prefix).compile()
    data = mujoco.MjData(model)
    place_robot(model, data, 0.0, 0.0, 0.0, prefix)
    walker = Walker(model, data, mode, WalkerConfig(), prefix=prefix)
    return model, data, walker


def _drive(walker: Walker, cmd: tuple[float, float, float], seconds: float) -> np.ndarray:
    """Trot with a fixed body command; return (t, x, y, unwrapped yaw) per control step."""
    walker.gait.start()
    out = []
    yaw_prev, yaw_acc = walker.pose()[2], 0.0
    for _ in range(round(seconds / walker.dt)):
        walker.control_step(np.array(cmd))
        assert walker.fall_reason() is None
        x, y, yaw = walker.pose()
        yaw_acc += (yaw - yaw_prev + math.pi) % (2 * math.pi) - math.pi
        yaw_prev = yaw
        out.append((walker.data.time, x, y, yaw_acc))
    return np.array(out)


def test_trots_forward_at_half_a_metre_per_second() -> None:
    _, _, walker = _setup()
    walker.stand(0.3)
    traj = _drive(walker, (0.6, 0.0, 0.0), 4.0)
    k = round(1.0 / walker.dt)  # skip the acceleration phase
    span = traj[-1] - traj[k]
    speed = span[1] / span[0]
    assert speed >= 0.5
    assert abs(span[2]) / span[0] < 0.1  # little lateral drift


def test_velocity_tracking_sideways_and_backwards() -> None:
    for cmd in ((0.0, 0.4, 0.0), (-0.4, 0.0, 0.0)):
        _, _, walker = _setup()
        traj = _drive(walker, cmd, 3.0)
        k = round(1.0 / walker.dt)
        span = traj[-1] - traj[k]
        v = np.array([span[1], span[2]]) / span[0]
        assert np.linalg.norm(v - np.array(cmd[:2])) < 0.1


def test_turns_in_place() -> None:
    _, _, walker = _setup()
    traj = _drive(walker, (0.0, 0.0, 1.0), 3.0)
    assert traj[-1, 3] > 1.5  # rad
    assert math.hypot(traj[-1, 1], traj[-1, 2]) < 0.25


@pytest.mark.parametrize("target", [(1.0, 0.0), (0.0, -1.0), (1.0, 1.0), (-1.0, 1.0)])
def test_reaches_neighbour_cell(target: tuple[float, float]) -> None:
    _, data, walker = _setup()
    calls = []
    res = walker.walk_to([target], timeout_s=8.0, on_control_step=lambda: calls.append(1))
    assert isinstance(res, MoveResult)
    assert res.status == "arrived", res
    assert math.dist(res.xy, target) <= 0.10
    assert abs(res.yaw) < 0.1  # heading held
    assert res.elapsed_s == pytest.approx(data.time)
    assert len(calls) == round(res.elapsed_s / walker.dt)
    assert res.distance_m >= math.hypot(*target) - 0.1


def test_no_fall_in_consecutive_random_neighbour_moves() -> None:
    _, _, walker = _setup(prefix="go1/")
    rng = np.random.default_rng(20240611)
    cell = np.zeros(2)
    errors = []
    for _ in range(20):
        cell = cell + NEIGHBOURS[int(rng.integers(len(NEIGHBOURS)))]
        res = walker.walk_to([cell], timeout_s=8.0)
        assert res.status == "arrived", res
        errors.append(math.dist(res.xy, cell))
    assert max(errors) <= 0.10


def test_passes_intermediate_targets_without_stopping() -> None:
    _, _, walker = _setup()
    res = walker.walk_to([(1.0, 0.0), (2.0, 0.0)], timeout_s=10.0)
    assert res.status == "arrived"
    assert math.dist(res.xy, (2.0, 0.0)) <= 0.10
    # Two separate 1 m moves take ~2 x 2.4 s; passing through is faster than 2 m at 0.5 m/s + 1.2 s.
    assert res.elapsed_s < 5.2


def test_timeout_is_reported() -> None:
    _, data, walker = _setup()
    res = walker.walk_to([(5.0, 0.0)], timeout_s=1.0)
    assert res.status == "timeout"
    assert 1.0 <= res.elapsed_s <= 1.0 + 2 * walker.dt
    assert 0.1 < res.xy[0] < 1.0


def test_fall_is_reported_not_raised() -> None:
    _, data, walker = _setup()
    trunk = walker.trunk_id

    def shove() -> None:
        data.xfrc_applied[trunk, 1] = 400.0  # N, sideways
        data.xfrc_applied[trunk, 3] = 60.0  # N m, roll

    res = walker.walk_to([(1.0, 0.0)], timeout_s=5.0, on_control_step=shove)
    assert res.status == "fell"
    assert "tilt" in res.reason or "height" in res.reason


def test_diverged_physics_is_reported_as_fell() -> None:
    _, data, walker = _setup()

    def poison() -> None:
        data.qvel[0] = float("nan")

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = walker.walk_to([(1.0, 0.0)], timeout_s=2.0, on_control_step=poison)
    assert res.status == "fell"
    assert res.reason == "physics diverged"


def test_planar_mode_moves_quickly() -> None:
    _, data, walker = _setup("planar", prefix="p/")
    res = walker.walk_to([(1.0, 1.0)], timeout_s=5.0)
    assert res.status == "arrived"
    assert math.dist(res.xy, (1.0, 1.0)) <= 0.08
    assert res.elapsed_s < 4.0
    assert abs(res.yaw) < 1e-3
    assert walker.walk_to([(3.0, 1.0)], timeout_s=0.5).status == "timeout"


def test_rotated_start_heading_is_held_while_walking_sideways() -> None:
    _, data, walker = _setup(prefix="go1/")
    place_robot(walker.model, data, 2.0, -1.0, 0.7, "go1/")
    walker.reset_controller()
    res = walker.walk_to([(3.0, -1.0)], timeout_s=8.0)
    assert res.status == "arrived", res
    assert math.dist(res.xy, (3.0, -1.0)) <= 0.10
    assert abs(res.yaw - 0.7) < 0.1


def _runner_like_moves(
    walker: Walker, seed: int, n: int
) -> list[tuple[tuple[int, int], MoveResult, float, float]]:
    """Decision sequence like sim/episode/runner.py's loop, robot starting at rest at (0.5, 0.5).

    Returns (step, result, max tilt [rad], arrival error [m]) per walked move.

    Why: the flat-ground benchmark walks diagonals as one target and never pauses, but the
    runner walks a diagonal as two targets (a 90-degree corner at full speed), often reverses
    the last move, and makes null decisions (no physics stepping at all between two moves).
    Falls with no collision only showed up in that mix. Here: 20 % null moves, 25 % reversals,
    the rest uniform over 8 directions, diagonals via a random orthogonal corner cell, and an
    occasional Walker.stand pause (the legged settle before the first scan).
    """
    rng = np.random.default_rng(seed)
    cell = np.array([0, 0])
    last: tuple[int, int] | None = None
    out = []
    d = walker.data
    for _ in range(n):
        r = rng.random()
        if r < 0.2:
            if r < 0.05:
                assert walker.stand(0.4) == "ok"
            continue
        if last is not None and r < 0.45:
            step = (-last[0], -last[1])
        else:
            step = NEIGHBOURS[int(rng.integers(len(NEIGHBOURS)))]
        target = cell + step
        route = []
        if step[0] and step[1]:
            route.append(cell + ((step[0], 0) if rng.random() < 0.5 else (0, step[1])) + 0.5)
        route.append(target + 0.5)
        tilt: list[float] = []

        def watch(tilt: list[float] = tilt) -> None:
            tilt.append(math.acos(min(1.0, float(d.xmat[walker.trunk_id, 8]))))

        res = walker.walk_to(route, timeout_s=20.0, on_control_step=watch)
        out.append((step, res, max(tilt), math.dist(res.xy, target + 0.5)))
        if res.status != "arrived":
            break
        cell, last = target, step
    return out


def test_no_fall_in_runner_like_moves_with_corners_reversals_and_pauses() -> None:
    """Regression: with the old controller (velocity integral compared with the raw command,
    so it wound up on every ramp; Raibert gain 0.08) this sequence fell on its 20th walked move
    (tilt 0.83 rad, flat ground, no collision; max tilt 0.16 rad with the fix)."""
    model, data, walker = _setup()
    place_robot(model, data, 0.5, 0.5, 0.0)
    walker.reset_controller()
    moves = _runner_like_moves(walker, seed=2, n=40)
    bad = [(step, res) for step, res, _, _ in moves if res.status != "arrived"]
    assert not bad, bad
    assert len(moves) >= 25
    assert sum(1 for step, _, _, _ in moves if all(step)) >= 8  # enough corner routes
    # Margin, not just "did not fall": the fall threshold is 0.8 rad.
    assert max(t for _, _, t, _ in moves) < 0.4
    assert max(e for _, _, _, e in moves) <= 0.10
