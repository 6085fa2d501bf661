"""Walking people (``arena.people``): kinematic bodies of a person's size on routes through
the arena's free space, seen by the LiDAR like any obstacle and nothing else.

Each person is a mocap body (``person_{k}``) with one capsule geom, ``radius_m`` wide and
``height_m`` tall, in the LiDAR's geom group: the explorer and the safety filter know of a
person only through the scans, as on the robot. A person walks from a free cell to another,
drawn uniformly from the largest free region, along the shortest 4-connected path of free
cells of the ground truth (their centres: a wall is at least half a cell away), at a speed
drawn from ``speed_mps`` per leg, and stands ``pause_s`` at each end before turning to the
next. Starts are free cells at least 2 m from the robot's. Everything is drawn from the
seed's people stream (``RunStreams.get("people")``), so a seed replays the same walks.

A person's geom collides with the robot's geoms only (its own contact bit ``BIT_PERSON``;
walls, floor and other people pass through it): each contact episode (touching again after
0.2 s apart) counts once in ``people_collisions`` (the summary), apart from the static
obstacles' ``collisions``. People move at the control rate (``update``, before each
control step's physics).
"""

from __future__ import annotations

from collections import deque

import mujoco
import numpy as np

from trailblaze.policy.mapping.worlds import World
from trailblaze.sim.go1 import constants as C

BIT_PERSON = 4
"""Contact bit of the people's geoms; the robot's geoms get it in their affinity."""
PERSON_RGBA = (0.85, 0.35, 0.2, 1.0)
GAP_S = 0.2


def add_people(spec: mujoco.MjSpec, count: int, radius: float, height: float) -> None:
    """``count`` mocap bodies ``person_{k}`` with a capsule each (parked far below the floor
    until ``People`` places them)."""
    half = max(height / 2 - radius, 0.01)
    for k in range(count):
        body = spec.worldbody.add_body(name=f"person_{k}", mocap=True, pos=[0.0, 0.0, -10.0])
        body.add_geom(name=f"person_{k}", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                      size=[radius, half, 0.0], pos=[0.0, 0.0, height / 2],
                      contype=BIT_PERSON, conaffinity=0, group=C.WORLD_GEOM_GROUP,
                      rgba=list(PERSON_RGBA))


def _path(free: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> list[tuple[int, int]]:
    """Shortest 4-connected path of free cells from a to b (both included; [a] if none)."""
    prev = {a: a}
    q = deque([a])
    rows, cols = free.shape
    while q:
        c = q.popleft()
        if c == b:
            break
        for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            n = (c[0] + di, c[1] + dj)
            if 0 <= n[0] < rows and 0 <= n[1] < cols and free[n] and n not in prev:
                prev[n] = c
                q.append(n)
    if b not in prev:
        return [a]
    out = [b]
    while out[-1] != a:
        out.append(prev[out[-1]])
    return out[::-1]


class People:
    """The walking people of a compiled world: their routes, their motion, their contacts."""

    def __init__(self, model: mujoco.MjModel, world: World, count: int,
                 speed_mps: tuple[float, float], pause_s: tuple[float, float],
                 rng: np.random.Generator, robot_xy: tuple[float, float]) -> None:
        self.model, self.world, self.rng = model, world, rng
        self.speed, self.pause = tuple(speed_mps), tuple(pause_s)
        self.mocap = np.array([model.body_mocapid[model.body(f"person_{k}").id]
                               for k in range(count)], dtype=np.int64)
        self.geoms = np.array([model.geom(f"person_{k}").id for k in range(count)])
        self._is_person = np.zeros(model.ngeom, dtype=bool)
        self._is_person[self.geoms] = True
        robot = (model.geom_group == C.ROBOT_GEOM_GROUP) & (
            (model.geom_conaffinity & C.BIT_OBSTACLE) != 0)
        model.geom_conaffinity[robot] |= BIT_PERSON  # the robot's body meets people
        model.body_conaffinity[np.unique(model.geom_bodyid[robot])] |= BIT_PERSON  # broadphase
        self._is_robot = np.asarray(model.geom_group == C.ROBOT_GEOM_GROUP)
        self.cells = np.argwhere(world.largest_region())
        centres = world.grid.cell_center(self.cells[:, 0], self.cells[:, 1])
        away = np.hypot(*(centres - np.asarray(robot_xy)).T) >= 2.0
        pool = self.cells[away] if away.any() else self.cells
        self.xy = np.zeros((count, 2))
        self.route: list[list[np.ndarray]] = []
        self.wait = np.zeros(count)
        self.v = np.zeros(count)
        for k in range(count):
            i, j = pool[rng.integers(len(pool))]
            self.xy[k] = world.grid.cell_center(int(i), int(j))
            self.route.append([])
            self._next_leg(k)
        self.collisions = 0
        self._touching = np.zeros(count, dtype=bool)
        self._last_touch = np.full(count, -np.inf)
        self.t = None

    def _next_leg(self, k: int) -> None:
        g = self.world.grid
        here = tuple(int(v) for v in g.world_to_cell(self.xy[k]))
        i, j = self.cells[self.rng.integers(len(self.cells))]
        path = _path(self.world.free, here, (int(i), int(j)))
        self.route[k] = [g.cell_center(*c) for c in path[1:]]
        self.v[k] = self.rng.uniform(*self.speed)
        self.wait[k] = self.rng.uniform(*self.pause)

    def place(self, data: mujoco.MjData) -> None:
        data.mocap_pos[self.mocap, :2] = self.xy
        data.mocap_pos[self.mocap, 2] = 0.0

    def update(self, data: mujoco.MjData) -> int:
        """Walk everyone to the time of ``data``; count new contacts; returns how many."""
        now = float(data.time)
        dt = 0.0 if self.t is None else max(0.0, now - self.t)
        self.t = now
        for k in range(len(self.mocap)):
            left = dt
            while left > 1e-12:
                if not self.route[k]:
                    if self.wait[k] > left:
                        self.wait[k] -= left
                        break
                    left -= self.wait[k]
                    self._next_leg(k)
                    if not self.route[k]:
                        continue
                to = self.route[k][0]
                d = float(np.hypot(*(to - self.xy[k])))
                step = self.v[k] * left
                if step >= d:
                    self.xy[k] = to
                    self.route[k].pop(0)
                    left -= d / self.v[k]
                else:
                    self.xy[k] += (to - self.xy[k]) * (step / d)
                    left = 0.0
        self.place(data)
        return self._contacts(data, now)

    def _contacts(self, data: mujoco.MjData, now: float) -> int:
        touching = np.zeros(len(self.mocap), dtype=bool)
        if data.ncon:
            g1, g2 = data.contact.geom1[:data.ncon], data.contact.geom2[:data.ncon]
            hit = (self._is_person[g1] & self._is_robot[g2]) | (self._is_person[g2] &
                                                                 self._is_robot[g1])
            for a, b in zip(g1[hit].tolist(), g2[hit].tolist(), strict=True):
                p = a if self._is_person[a] else b
                touching[int(np.flatnonzero(self.geoms == p)[0])] = True
        new = touching & ~self._touching & (now - self._last_touch > GAP_S)
        self._last_touch[touching] = now
        self._touching = touching
        self.collisions += int(new.sum())
        return int(new.sum())
