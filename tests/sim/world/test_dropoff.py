"""Drop-offs: seeded holes of whole cells, a real hole in the legged floor, a keepout layer the
robot is given, and what happens without it (a planar fall counted as a drop-off)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

from trailblaze.policy.mapping.dynamic import LiveMap
from trailblaze.policy.mapping.grid import OCCUPIED
from trailblaze.policy.mapping.worlds import WorldError, world_from_obstacles
from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import build_setting, run_scenario
from trailblaze.sim.go1.stack import make_walker
from trailblaze.sim.scenario.loading import parse_scenario
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.assembly import build_world
from trailblaze.sim.world.dropoff import DropoffWatch, hole_cells, keepout_border
from trailblaze.sim.world.spec import ArenaSpec

ARENA = {"kind": "indoor", "size_m": [20.0, 12.0], "cell_size_m": 0.5}


def _arena(seed: int, **dropoff):
    spec = ArenaSpec.model_validate_json(json.dumps({**ARENA, "indoor": {"dropoff": dropoff}}))
    return build_arena(spec, np.random.default_rng(seed))


def test_holes_seeded_in_the_truth_and_drawn_last() -> None:
    a, b = _arena(3, enabled=True, count=2), _arena(3, enabled=True, count=2)
    off = _arena(3)
    assert len(a.holes) == 2 and np.array_equal(a.holes, b.holes)
    assert len(off.holes) == 0
    cells = hole_cells(a.grid, a.holes)
    assert cells.sum() >= 2 * 4  # 1-1.5 m on a side: 2-3 cells
    assert a.world.occupied[cells].all() and not off.world.occupied[cells].any()
    # the rest of the building is what the same seed draws without them
    assert np.array_equal(a.world.occupied & ~cells, off.world.occupied)
    assert np.array_equal(a.world.boxes, off.world.boxes)


def test_too_many_holes_name_the_field() -> None:
    with pytest.raises(WorldError, match="count 10"):
        _arena(0, enabled=True, count=10, size_m=[2.5, 2.5])


@pytest.mark.parametrize(("sets", "needle"), [
    (["arena.indoor.dropoff.size_m=[2.0, 1.0]"], "need min <= max"),
    (["arena.indoor.dropoff.depth_m=0"], "must be > 0"),
])
def test_bad_dropoff_exits_2(tmp_path: Path, sets: list[str], needle: str, one_line) -> None:
    p = tmp_path / "x.yaml"
    p.write_text("name: x\narena: {kind: indoor, size_m: [12.0, 10.0], cell_size_m: 0.5}\n",
                 encoding="utf-8")
    args = [a for s in sets for a in ("--set", s)]
    assert main(["run", str(p), "--no-progress", *args]) == 2
    one_line("arena.indoor.dropoff", needle)


def test_legged_robot_over_a_hole_really_falls() -> None:
    arena = _arena(3, enabled=True, depth_m=1.0)
    cx, cy = arena.holes[0, :2]
    # a world whose truth lets the robot be placed there: the floor keeps its hole
    world = world_from_obstacles(arena.grid, arena.world.circles, arena.world.boxes)
    over = replace(arena, world=world)
    model, data, info = build_world(over, "legged", (cx, cy), 0.0)
    walker = make_walker(model, data, "legged")
    assert walker.stand(0.6, lambda: None).startswith("trunk height")
    model, data, info = build_world(arena, "legged", arena.central_start(), 0.0)
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor_0") >= 0
    assert make_walker(model, data, "legged").stand(0.6, lambda: None) == "ok"


def test_watch_counts_entries_and_planar_falls() -> None:
    class Data:
        time = 1.0
        xpos = np.zeros((2, 3))

    d = Data()
    w = DropoffWatch(np.array([[2.0, 2.0, 0.5, 0.5]]), (0.45, 0.22), d, 1, planar=True)
    d.xpos[1, :2] = (0.9, 2.0)  # footprint 0.15 m short of the hole
    assert not w.update() and w.fall_reason() is None
    d.xpos[1, :2] = (1.2, 2.0)  # footprint in, centre not
    assert w.update() and w.count == 1 and w.fall_reason() is None
    assert not w.update() and w.count == 1  # one entry, one event
    d.xpos[1, :2] = (1.8, 2.0)
    assert "drop-off" in w.fall_reason()


def test_keepout_stays_occupied_and_blocks_the_footprint() -> None:
    arena = _arena(3, enabled=True)
    cells = hole_cells(arena.grid, arena.holes)
    amap = LiveMap(arena.grid, 5.0, clearance=(0.45, 0.22))
    amap.set_keepout(cells, keepout_border(arena.holes))
    from trailblaze.policy.mapping.occupancy import Scan
    (i, j), = np.argwhere(cells)[:1]
    origin = arena.grid.cell_center(i, j)
    angles = np.linspace(-np.pi, np.pi, 360, endpoint=False)
    amap.integrate(Scan(origin, angles, np.full(360, 5.0), 5.0))  # beams pass over the hole
    assert (amap.state[cells] == OCCUPIED).all()
    ring = np.zeros_like(cells)
    rows = np.flatnonzero(cells.any(axis=1))
    cols = np.flatnonzero(cells.any(axis=0))
    ring[rows.min() - 1:rows.max() + 2, cols.min() - 1:cols.max() + 2] = True
    assert (amap.nav_state()[ring] == OCCUPIED).all()  # no cell touching it either


POLICY = '''
import numpy as np
TARGET = {target}

class IntoTheHole:
    def reset(self, rng):
        pass

    def act(self, view):
        best, d0 = 4, None
        for a in np.flatnonzero(view.feasible):
            i, j = view.cell[0] + view.moves[a][0], view.cell[1] + view.moves[a][1]
            d = max(abs(i - TARGET[0]), abs(j - TARGET[1]))
            if d0 is None or d < d0:
                best, d0 = int(a), d
        return best
'''


@pytest.mark.parametrize("marked", [True, False])
def test_planar_run_into_a_hole(tmp_path: Path, marked: bool) -> None:
    """An explorer heading straight for the hole: with the map's keepout the filter stops it
    short (no event); without it the robot walks in and the run ends as a fall."""
    base = {"name": "drop", "seed": 1000, "arena": {
        **ARENA, "indoor": {"dropoff": {"enabled": True, "marked": marked}}},
        "locomotion": "planar", "explorer": {"name": f"{tmp_path / 'into.py'}:IntoTheHole"},
        "limits": {"max_decisions": 12, "stuck_decisions": 0}}
    arena = build_setting(parse_scenario(base))[0]
    cells = np.argwhere(hole_cells(arena.grid, arena.holes))
    target = tuple(int(v) for v in cells[len(cells) // 2])
    (tmp_path / "into.py").write_text(POLICY.format(target=target), encoding="utf-8")
    free = np.argwhere(arena.world.free)
    d = np.abs(free - np.array(target)).max(axis=1)
    start = free[np.flatnonzero(d == 4)[0]]
    s = parse_scenario({**base, "start": [int(start[0]), int(start[1])]})
    got = run_scenario(s, handle_signals=False).summary
    if marked:
        assert got["dropoffs"] == 0 and got["status"] != "fell", got["reason"]
    else:
        assert got["dropoffs"] == 1 and got["status"] == "fell", got["reason"]
        assert "drop-off" in got["reason"]
