"""The hardware suite's LiDAR is an RPLIDAR A2's: every entry's scan takes its time and has a
blind zone; the noisy ones drop beams in runs; hardware_like has the encoder offsets too."""

from __future__ import annotations

from trailblaze.sim.gate.suite import load_suite
from trailblaze.sim.scenario.loading import load_scenario, override

FRONTIER = {"explorer.name": "frontier", "explorer.checkpoint": None}


def test_every_hardware_entry_has_the_lidar_as_sensors_are() -> None:
    suite = load_suite("hardware", FRONTIER)
    for e in suite.entries:
        s = override(load_scenario(e.scenario_path), e.overrides)
        lid = s.robot.lidar
        assert (lid.scan_period_s, lid.min_range_m) == (0.1, 0.15), e.label
        assert lid.dropout == 0 or lid.dropout_run_beams == 4, e.label
        if e.label == "hardware_like":
            assert s.randomize.joint_offset_rad == 0.02
            assert s.randomize.motor_strength == (0.9, 1.1)
