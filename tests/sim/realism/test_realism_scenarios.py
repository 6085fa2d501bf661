"""The shipped realism scenarios: they load, the noisy ones differ from their base only in the
sensing, hardware_like sets every realism knob and runs legged to its end on several seeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailblaze.resources import shipped_scenarios
from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.go1.walker import Walker
from trailblaze.sim.realism.estimator import PoseEstimator
from trailblaze.sim.realism.randomize import Randomize
from trailblaze.sim.realism.sensor_noise import Control, ControlRealism
from trailblaze.sim.scenario.loading import load_scenario, override
from trailblaze.sim.scenario.model import Lidar, Localization, Robot
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.spec import ArenaSpec

NOISY = {"realism/lab_4x5_noisy": "lab_4x5", "realism/lab_6x5_noisy": "lab_6x5",
         "realism/nominal_noisy": "nominal"}
KEPT = {"realism/rough", "realism/low_obstacles", "realism/quick_noisy", "realism/hardware_like",
        "realism/rough_forest"}


def test_the_realism_scenarios_are_shipped_and_load() -> None:
    shipped = shipped_scenarios()
    assert set(NOISY) | KEPT <= set(shipped)
    for name in set(NOISY) | KEPT:
        s = load_scenario(shipped[name])
        assert s.name == name.split("/")[1]
        assert shipped[name].read_text().startswith(f"# {s.name}: ")


@pytest.mark.parametrize("name", sorted(NOISY))
def test_a_noisy_variant_is_its_base_plus_the_sensing(name: str) -> None:
    shipped = shipped_scenarios()
    noisy, base = load_scenario(shipped[name]), load_scenario(shipped[NOISY[name]])
    r = noisy.robot
    assert r.localization.mode == "odometry" and r.latency_s > 0
    assert r.lidar.noise_std_m > 0 and r.lidar.dropout > 0 and r.lidar.tilt_with_body
    keep = {"beams", "range_m", "mount_height_m"}
    assert r.lidar.model_dump(include=keep) == base.robot.lidar.model_dump(include=keep)
    sensing = {"lidar", "localization", "latency_s"}
    assert r.model_dump(exclude=sensing) == base.robot.model_dump(exclude=sensing)
    same = noisy.model_dump(exclude={"name", "robot"})
    assert same == base.model_dump(exclude={"name", "robot"})


def test_the_rough_forest_is_the_nominal_forest_on_rough_ground() -> None:
    shipped = shipped_scenarios()
    rough, base = load_scenario(shipped["realism/rough_forest"]), load_scenario(shipped["nominal"])
    assert rough.arena.terrain.kind == "rough" and rough.arena.terrain.amplitude_m > 0
    assert rough.locomotion == "legged"
    assert rough.arena.model_dump(exclude={"terrain"}) == base.arena.model_dump(exclude={"terrain"})
    assert rough.model_dump(exclude={"name", "arena"}) == base.model_dump(exclude={"name", "arena"})


def test_hardware_like_sets_every_realism_knob() -> None:
    s = load_scenario(shipped_scenarios()["realism/hardware_like"])
    r = s.robot
    lidar_knobs = {"noise_std_m", "dropout", "quantization_m", "tilt_with_body",
                   "dropout_run_beams", "min_range_m", "scan_period_s"}
    assert all(getattr(r.lidar, k) != getattr(Lidar(), k) for k in lidar_knobs)
    assert r.localization.mode == "odometry" != Localization().mode
    assert not r.localization.scan_matching  # odometry alone: the harsher case
    assert r.latency_s > Robot().latency_s and r.model_revision == "menagerie_2024"
    assert r.actuation.latency_s > Robot().actuation.latency_s
    assert all(getattr(r.control, k) != getattr(Control(), k) for k in Control.model_fields)
    # The delay is fixed (robot.actuation), not drawn; the trunk COM offset is left out (the
    # walker falls with it: docs/REALISM.md).
    left_out = {"actuation_latency_s", "com_offset_m"}
    assert all(getattr(s.randomize, k) is not None for k in Randomize.model_fields
               if k not in left_out)
    assert all(getattr(s.randomize, k) is None for k in left_out)
    assert s.arena.terrain.kind != "flat" and s.locomotion == "legged"


@pytest.mark.parametrize("seed", [0, 1])
def test_hardware_like_runs_legged_to_its_end(seed: int) -> None:
    path = shipped_scenarios()["realism/hardware_like"]
    s = override(load_scenario(path), {"seed": seed, "limits.max_decisions": 4})
    got = run_scenario(s, scenario_path=path, handle_signals=False).summary
    assert got["status"] in {"target_reached", "budget_spent", "stuck", "fell"}, got["reason"]
    assert got["decisions"] >= 1
    assert got["pose_error_m"]["max"] > 0  # odometry drifts
    assert set(got["control"]) == {"physics_steps", "max_joint_speed_rad_s",
                                   "torque_limited_share"}
    assert {"payload_kg", "friction", "motor_strength", "pd_gain_scale", "lidar_offset_m",
            "pushes"} <= set(got["randomized"])


def test_hardware_like_odometry_error_grows_with_distance_walked_legged() -> None:
    """hardware_like's odometry and control noise on the legged walker walking a 1 m square
    three times (seeds 0-1): the error is above zero, larger after ~12 m than after ~1 m
    (measured: 0.007 / 0.051 m after the first metre, 0.037 / 0.091 m at the end)."""
    hw = load_scenario(shipped_scenarios()["realism/hardware_like"]).robot
    near, far = [], []
    for seed in (0, 1):
        arena = build_arena(ArenaSpec(size_m=(8.0, 8.0)), np.random.default_rng(0))
        model, data, info = build_world(arena, "legged", (3.5, 3.5), 0.0)
        walker = Walker(model, data, "legged", prefix=info.prefix)
        ctl = ControlRealism(hw.control, model, data, np.random.default_rng(seed), info.prefix)
        walker.sensor_noise = ctl
        walker.physics_hooks.append(ctl)
        walker.reset_controller()
        trunk = model.body(info.prefix + "trunk").id
        est = PoseEstimator(hw.localization, model, data, trunk, info.prefix,
                            np.random.default_rng(seed))
        walker.pose_source = est.pose
        assert walker.stand(0.5, est.update) == "ok"
        errors, walked = [], 0.0
        for xy in [(4.5, 3.5), (4.5, 4.5), (3.5, 4.5), (3.5, 3.5)] * 3:
            res = walker.walk_to([xy], 15.0, est.update)
            assert res.status != "fell", res
            walked += res.distance_m
            e, t = est.pose(), est.truth()
            errors.append(math.hypot(e[0] - t[0], e[1] - t[1]))
        assert walked > 9
        near.append(errors[0])
        far.append(errors[-1])
    assert min(near) > 0
    assert np.mean(far) > 1.5 * np.mean(near), (near, far)
