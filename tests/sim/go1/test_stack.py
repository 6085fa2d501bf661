"""The velocity-command interface: the default stack is today's walker, the MPC stack walks the
Go1 at 0.5 m/s through the same interface, planar runs apply a fitted tracking."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from trailblaze.sim.errors import InputError
from trailblaze.sim.go1.model import flat_world_spec, place_robot
from trailblaze.sim.go1.mpc import MpcWalker
from trailblaze.sim.go1.stack import make_walker
from trailblaze.sim.go1.walker import Walker
from trailblaze.sim.realism.tracking import TrackedWalker, Tracking
from trailblaze.sim.scenario.loading import parse_scenario


def _world(mode: str = "legged") -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = flat_world_spec(mode, "go1/").compile()  # type: ignore[arg-type]
    data = mujoco.MjData(model)
    place_robot(model, data, 0.0, 0.0, 0.0, "go1/")
    return model, data


def test_default_is_the_raibert_walker_itself() -> None:
    model, data = _world()
    # Not a subclass: the same code runs.
    assert type(make_walker(model, data, prefix="go1/")) is Walker
    assert parse_scenario({"name": "x"}).robot.controller == "raibert"
    assert type(make_walker(model, data, "legged", "mpc", prefix="go1/")) is MpcWalker
    with pytest.raises(ValueError, match="raibert, mpc"):
        make_walker(model, data, "legged", "pid", prefix="go1/")  # type: ignore[arg-type]


def test_unknown_controller_is_bad_input() -> None:
    with pytest.raises(InputError, match=r"robot\.controller.*'raibert'.*'mpc'"):
        parse_scenario({"name": "x", "robot": {"controller": "pid"}}, "s.yaml")


def test_mpc_tracks_half_a_metre_per_second_forward_and_sideways() -> None:
    model, data = _world()
    w = make_walker(model, data, "legged", "mpc", prefix="go1/")
    w.reset_controller()
    assert w.stand(0.4) == "ok"
    w.gait.start()
    s_vel = int(model.sensor("go1/imu_vel").adr[0])
    for cmd in ((0.5, 0.0, 0.0), (0.0, 0.5, 0.0)):
        seen = []
        for k in range(round(2.0 / w.dt)):
            w.control_step(np.array(cmd))
            assert w.fall_reason() is None
            if k * w.dt >= 1.0:
                seen.append(data.sensordata[s_vel:s_vel + 2].copy())
        v = np.mean(seen, axis=0)
        assert np.allclose(v, cmd[:2], atol=0.08), (cmd, v)
    assert w.solves > 50 and w.failures == 0
    assert 11.0 < w.mass < 14.0  # the whole robot's mass, from the model


def test_mpc_arrives_through_the_shared_waypoint_follower() -> None:
    model, data = _world()
    w = make_walker(model, data, "legged", "mpc", prefix="go1/")
    w.reset_controller()
    w.stand(0.3)
    res = w.walk_to([(1.0, 0.0)], timeout_s=8.0)
    assert res.status == "arrived", res.reason
    assert np.hypot(res.xy[0] - 1.0, res.xy[1]) < 0.08


def test_planar_tracking_gain_and_lag_apply() -> None:
    model, data = _world("planar")
    w = TrackedWalker(model, data, Tracking(gain=(0.5, 1.0, 1.0), lag_s=0.2),
                      np.random.default_rng(0), prefix="go1/")
    w.reset_controller()
    speeds = []
    for _ in range(round(2.0 / w.dt)):
        w.control_step(np.array([0.4, 0.0, 0.0]))
        speeds.append(w.planar_speed())
    assert speeds[round(0.2 / w.dt) - 1] < 0.7 * 0.2  # still lagging after one time constant
    assert abs(speeds[-1] - 0.2) < 0.01  # gain 0.5 of 0.4 m/s


def test_identity_tracking_moves_like_the_plain_walker() -> None:
    out = []
    for tracked in (False, True):
        model, data = _world("planar")
        w = (TrackedWalker(model, data, Tracking(), np.random.default_rng(0), prefix="go1/")
             if tracked else Walker(model, data, "planar", prefix="go1/"))
        w.reset_controller()
        for _ in range(25):
            w.control_step(np.array([0.3, -0.2, 0.4]))
        out.append(data.qpos.copy())
    assert np.array_equal(out[0], out[1])


def test_a_planar_run_applies_robot_tracking_end_to_end() -> None:
    from trailblaze.resources import SCENARIOS_DIR
    from trailblaze.sim.episode.runner import run_scenario
    from trailblaze.sim.scenario.loading import load_scenario, override

    quick = SCENARIOS_DIR / "quick.yaml"
    base = {"locomotion": "planar", "limits.max_decisions": 3, "explorer.name": "frontier"}
    out = []
    for extra in ({}, {"robot.tracking": {"gain": [0.7, 0.7, 0.9], "lag_s": 0.15,
                                          "bias": [0.01, 0.0, 0.0],
                                          "noise_std": [0.02, 0.02, 0.02]}}):
        s = override(load_scenario(quick), {**base, **extra})
        out.append(run_scenario(s, scenario_path=quick, handle_signals=False).summary)
    plain, tracked = out
    assert plain["controller"] == tracked["controller"] == "planar"
    assert tracked["scenario_effective"]["robot"]["tracking"]["lag_s"] == 0.15
    assert plain["decisions"] == tracked["decisions"] == 3
    # A slower, lagging robot takes longer for the same moves.
    assert tracked["sim_time_s"] > plain["sim_time_s"]


def test_the_mpc_friction_pyramid_fits_the_slipperiest_hardware_floor() -> None:
    """The box pyramid (|fx|, |fy| <= mu fz) reaches sqrt(2) mu on its diagonals; at mu 0.5 it
    asked a foot on hardware_like's 0.43 floor for 0.71 fz sideways and the foot slid (seed
    305 fell). The diagonal may exceed the lowest floor friction hardware_like draws by at
    most 10 %."""
    from trailblaze.resources import shipped_scenarios
    from trailblaze.sim.go1.mpc_gait import MpcConfig
    from trailblaze.sim.scenario.loading import load_scenario

    hw = load_scenario(shipped_scenarios()["realism/hardware_like"])
    assert hw.randomize.friction is not None
    assert MpcConfig().mu * np.sqrt(2.0) <= 1.1 * hw.randomize.friction[0]


@pytest.mark.slow
def test_the_mpc_walks_the_hardware_loop_on_a_slippery_floor() -> None:
    """hardware_like's realism (20 ms lag, pushes, noise) on a 0.35 floor, the loop of
    scripts.mpc_lag_walk, seed 2: with the pyramid at mu 0.5 the trunk rolled over after
    4.8 s; at 0.3 the loop is walked."""
    from scripts.mpc_lag_walk import walk

    out = walk(0.02, 2, "mpc", {}, {"randomize.friction": [0.35, 0.35]})
    assert out.startswith("ok"), out
