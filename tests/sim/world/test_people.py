"""Walking people: routes through free space at their speed, seen by the LiDAR, contacts
counted apart from the obstacles'."""

from __future__ import annotations

import json

import mujoco
import numpy as np

from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.episode.streams import RunStreams
from trailblaze.sim.scenario.loading import parse_scenario
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.lidar import MujocoLidar
from trailblaze.sim.world.people import People
from trailblaze.sim.world.spec import ArenaSpec


def _setup(count: int = 2):
    spec = ArenaSpec.model_validate_json(json.dumps({
        "kind": "indoor", "size_m": [12.0, 10.0], "cell_size_m": 0.5,
        "people": {"count": count, "speed_mps": [0.8, 1.2]}}))
    arena = build_arena(spec, np.random.default_rng(0))
    start = arena.central_start()
    model, data, info = build_world(arena, "planar", start)
    ppl = People(model, arena.world, count, (0.8, 1.2), (0.5, 1.0), RunStreams(0).get("people"),
                 tuple(start))
    ppl.place(data)
    mujoco.mj_forward(model, data)
    return arena, model, data, info, ppl, start


def test_people_walk_free_space_at_their_speed() -> None:
    arena, model, data, _, ppl, _ = _setup()
    before = ppl.xy.copy()
    path = [before.copy()]
    for _ in range(200):  # 10 s of sim time in 0.05 s steps
        data.time += 0.05
        ppl.update(data)
        path.append(ppl.xy.copy())
    steps = np.linalg.norm(np.diff(np.array(path), axis=0), axis=2)
    assert steps.max() <= 1.2 * 0.05 + 1e-9  # never faster than the fastest draw
    assert steps.sum(axis=0).min() > 2.0  # everyone walked
    cells = arena.grid.world_to_cell(np.array(path).reshape(-1, 2))
    assert arena.world.free[cells[:, 0], cells[:, 1]].all()  # only through free cells
    assert np.allclose(data.mocap_pos[ppl.mocap, :2], ppl.xy)


def test_lidar_sees_people_and_contacts_count_apart() -> None:
    arena, model, data, info, ppl, start = _setup(1)
    ppl.xy[0] = np.asarray(start) + [1.0, 0.0]
    ppl.route[0], ppl.wait[0] = [], 1e9  # stand there
    ppl.place(data)
    mujoco.mj_forward(model, data)
    lidar = MujocoLidar(model, 360, 5.0, site=info.lidar_site)
    lidar.scan(data)
    assert model.geom("person_0").id in set(lidar.geomid.tolist())
    assert ppl.collisions == 0
    ppl.xy[0] = np.asarray(start) + [0.3, 0.0]  # into the robot's body
    ppl.place(data)
    for _ in range(5):
        mujoco.mj_step(model, data)
        ppl.update(data)
    assert ppl.collisions == 1


def test_people_in_a_run_summary() -> None:
    s = parse_scenario({"name": "p", "seed": 1, "arena": {
        "kind": "indoor", "size_m": [12.0, 10.0], "cell_size_m": 0.5,
        "people": {"count": 2}}, "locomotion": "planar", "limits": {"max_decisions": 15}})
    got = run_scenario(s, handle_signals=False).summary
    assert got["status"] != "error", got.get("traceback")
    assert isinstance(got["people_collisions"], int) and got["collisions"] == 0
