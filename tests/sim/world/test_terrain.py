"""Terrain: the ground a ray cast measures is the configured one, obstacles stand on it, a body
touching it is counted, the random streams stay independent, bad values exit 2."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import build_setting
from trailblaze.sim.episode.streams import PATHS, RunStreams
from trailblaze.sim.go1 import constants as C
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.spec import ArenaSpec
from trailblaze.sim.world.terrain import GroundContactMonitor, ground_below


def _world(terrain: dict, seed: int = 0, **arena: object):
    spec = ArenaSpec.model_validate({"terrain": terrain, **arena}, strict=False)
    a = build_arena(spec, np.random.default_rng(seed), ground_rng=np.random.default_rng(seed + 1))
    return a, build_world(a, "legged", prefix="go1/")


def _ground(model: mujoco.MjModel, data: mujoco.MjData, x: float, y: float) -> float:
    z = ground_below(model, data, np.array([x, y, 2.0]))
    assert z is not None
    return z


def test_a_step_of_the_configured_height_under_the_feet() -> None:
    _, (model, data, _) = _world({"kind": "steps", "step_height_m": 0.07, "step_x_m": [5.0, 7.0]})
    assert _ground(model, data, 6.0, 3.3) == pytest.approx(0.07, abs=1e-6)
    assert _ground(model, data, 6.9, 0.2) == pytest.approx(0.07, abs=1e-6)
    assert _ground(model, data, 4.9, 3.3) == pytest.approx(0.0, abs=1e-6)
    assert _ground(model, data, 7.1, 3.3) == pytest.approx(0.0, abs=1e-6)


def test_a_slope_rises_by_its_angle() -> None:
    arena, (model, data, _) = _world({"kind": "slope", "angle_deg": 8.0})
    for x in (1.0, 4.0, 7.5):
        want = math.tan(math.radians(8.0)) * (x - 4.0)
        assert _ground(model, data, x, 2.0) == pytest.approx(want, abs=1e-6)
        assert arena.ground.height_at(x, 2.0) == pytest.approx(want, abs=1e-12)


def test_rough_ground_stays_within_its_amplitude() -> None:
    amp = 0.04
    arena, (model, data, _) = _world({"kind": "rough", "amplitude_m": amp})
    xs = np.linspace(0.1, 7.9, 40)
    z = np.array([[_ground(model, data, x, y) for x in xs] for y in xs])
    assert z.min() >= -1e-9 and z.max() <= amp + 1e-9
    assert z.max() - z.min() > 0.5 * amp  # really rough, not flat
    model_z = np.array([[arena.ground.height_at(x, y) for x in xs] for y in xs])
    assert np.abs(model_z - z).max() < 0.25 * amp  # MuJoCo's triangles vs our bilinear


def test_obstacles_stand_on_the_terrain() -> None:
    arena, (model, data, info) = _world(
        {"kind": "steps", "step_height_m": 0.1, "step_x_m": [2.0, 6.0]},
        obstacles={"boxes": {"height_m": 0.5}, "explicit": [
            {"shape": "box", "center_m": [4.0, 6.5], "half_extent_m": [0.3, 0.3]}]})
    g = model.geom("box_0").id
    top = data.geom_xpos[g, 2] + model.geom_size[g, 2]
    bottom = data.geom_xpos[g, 2] - model.geom_size[g, 2]
    assert top == pytest.approx(0.1 + 0.5) and bottom <= 1e-12


def test_flat_default_keeps_the_feet_only_floor() -> None:
    _, (model, _, _) = _world({})
    robot = model.geom_group == C.ROBOT_GEOM_GROUP
    touching = robot & ((model.geom_conaffinity & C.BIT_FLOOR) != 0)
    assert set(np.flatnonzero(touching)) == {model.geom("go1/" + n).id for n in C.FOOT_GEOMS}


def test_a_trunk_on_the_ground_is_counted_and_is_a_fall() -> None:
    _, (model, data, _) = _world({"kind": "steps", "step_height_m": 0.05})
    mon = GroundContactMonitor(model, "go1/")
    data.qpos[2] = 0.03  # the trunk box (0.057 half height) sunk into the ground
    mujoco.mj_forward(model, data)
    mujoco.mj_step(model, data)
    mon.after_physics_step(data)
    assert mon.count == 1 and "trunk" in (mon.fall_reason() or "")


def test_the_realism_stream_leaves_the_others_alone() -> None:
    for seed in (0, 7, 2**40):
        three = np.random.SeedSequence(seed).spawn(3)
        more = np.random.SeedSequence(seed).spawn(PATHS["terrain"][0] + 1)
        for a, b in zip(three, more, strict=False):
            assert a.generate_state(4).tolist() == b.generate_state(4).tolist()
    one, again, other = (RunStreams(s).get("terrain") for s in (3, 3, 4))
    assert one.random() == again.random() != other.random()


def test_terrain_does_not_move_the_obstacle_draw(quick_scenario) -> None:
    def setting(seed: int, **more: object):
        return build_setting(quick_scenario(seed=seed, locomotion="legged", **more))

    flat = setting(5, arena__obstacles__cylinders__count=3)
    rough = setting(5, arena__obstacles__cylinders__count=3, arena__terrain__kind="rough")
    assert np.array_equal(flat[0].world.circles, rough[0].world.circles)
    assert flat[1] == rough[1]
    z1, z2, z1b = (setting(seed, arena__terrain__kind="rough")[0].ground.heights
                   for seed in (5, 6, 5))
    assert np.array_equal(z1, z1b) and not np.array_equal(z1, z2)


@pytest.mark.parametrize(("field", "needle"), [
    ("arena.terrain.amplitude_m=0.5", "arena.terrain.amplitude_m: must be <= 0.2"),
    ("arena.terrain.kind=lava", "arena.terrain.kind: must be one of"),
    ("arena.terrain.angle_deg=45", "arena.terrain.angle_deg: must be <= 20"),
])
def test_a_bad_terrain_value_exits_2_naming_the_field(
        field: str, needle: str, tmp_path: Path, one_line,
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run", "quick", "--set", field]) == 2
    one_line(needle)


def test_uneven_ground_with_the_planar_body_exits_2(tmp_path: Path, one_line,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run", "quick", "--locomotion", "planar", "--set",
                 "arena.terrain.kind=slope"]) == 2
    one_line("arena.terrain.kind: 'slope' needs locomotion legged")
