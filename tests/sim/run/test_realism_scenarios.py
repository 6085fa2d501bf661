"""The shipped realism scenarios: they load, the noisy ones differ from their base only in the
sensing, hardware_like sets every realism knob and runs legged to its end on several seeds."""

from __future__ import annotations

import pytest

from trailblaze.resources import shipped_scenarios
from trailblaze.sim.run.control import Control
from trailblaze.sim.run.randomize import Randomize
from trailblaze.sim.run.runner import run_scenario
from trailblaze.sim.run.scenario import load_scenario, override
from trailblaze.sim.run.scenario_model import Lidar, Localization, Robot

NOISY = {"realism/lab_4x5_noisy": "lab_4x5", "realism/lab_6x5_noisy": "lab_6x5",
         "realism/nominal_noisy": "nominal"}
KEPT = {"realism/rough", "realism/low_obstacles", "realism/quick_noisy", "realism/hardware_like"}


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


def test_hardware_like_sets_every_realism_knob() -> None:
    s = load_scenario(shipped_scenarios()["realism/hardware_like"])
    r = s.robot
    lidar_knobs = {"noise_std_m", "dropout", "quantization_m", "tilt_with_body"}
    assert all(getattr(r.lidar, k) != getattr(Lidar(), k) for k in lidar_knobs)
    assert r.localization.mode == "odometry" != Localization().mode
    assert r.latency_s > Robot().latency_s and r.model_revision != Robot().model_revision
    assert all(getattr(r.control, k) != getattr(Control(), k) for k in Control.model_fields)
    assert all(getattr(s.randomize, k) is not None for k in Randomize.model_fields)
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
