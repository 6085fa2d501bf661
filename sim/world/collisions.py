"""Collision counting: robot geoms touching obstacles or walls, as discrete events.

An event starts when the robot touches an obstacle or wall geom at an ``update`` and did not
touch that geom at the previous ``update``; a touch persisting over consecutive updates is
one event, however many robot parts take part (a head-on bump hits both hips at once). The
event names the robot body of the deepest contact and lists every body touching. Updates are
meant once per control step, so a contact that breaks and re-forms between two updates is one
event, and a touch lasting less than the update period can be missed.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import mujoco
import numpy as np

from trailblaze.sim.go1 import constants as C


@dataclass(frozen=True)
class CollisionEvent:
    """One collision: when, which robot body part, which obstacle or wall, where."""

    time: float
    """Simulation time at the update that saw the contact begin, seconds."""
    body: str
    """Robot body of the deepest contact (e.g. 'trunk', 'FR_hip')."""
    obstacle: str
    """Obstacle or wall geom name (e.g. 'cylinder_3', 'wall_north')."""
    position: tuple[float, float, float]
    """Deepest contact point, world frame, metres."""
    robot_geom: int
    obstacle_geom: int
    bodies: tuple[str, ...] = ()
    """Every robot body touching the obstacle at that update."""


class CollisionMonitor:
    """Counts collision events between the robot and the world's obstacles and walls.

    model: the compiled world. obstacle_geoms: ids of obstacle/wall geoms (e.g.
    ``WorldInfo.obstacles``); by default every world-body geom in ``WORLD_GEOM_GROUP`` with
    the obstacle collision bit. robot_group: geom group of the robot (``ROBOT_GEOM_GROUP``).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        obstacle_geoms: Iterable[int] | None = None,
        robot_group: int = C.ROBOT_GEOM_GROUP,
    ) -> None:
        self.model = model
        self.is_robot = np.asarray(model.geom_group == robot_group)
        if obstacle_geoms is None:
            self.is_obstacle = (
                (model.geom_group == C.WORLD_GEOM_GROUP)
                & (model.geom_bodyid == 0)
                & ((model.geom_contype & C.BIT_OBSTACLE) != 0)
            )
        else:
            self.is_obstacle = np.zeros(model.ngeom, dtype=bool)
            self.is_obstacle[np.fromiter(obstacle_geoms, dtype=np.int64)] = True
        self.events: list[CollisionEvent] = []
        self._active: set[int] = set()

    @property
    def count(self) -> int:
        """Number of collision events so far."""
        return len(self.events)

    @property
    def in_contact(self) -> bool:
        """Whether any robot part touched an obstacle at the last update."""
        return bool(self._active)

    def reset(self) -> None:
        """Forget all events and the current contacts."""
        self.events.clear()
        self._active.clear()

    def update(self, data: mujoco.MjData) -> list[CollisionEvent]:
        """Read ``data.contact``; record and return the events that began since last update."""
        new: list[CollisionEvent] = []
        n = data.ncon
        if n == 0:
            self._active = set()
            return new
        con = data.contact
        geom = np.asarray(con.geom[:n])
        live = np.asarray(con.exclude[:n]) == 0
        g1, g2 = geom[:, 0], geom[:, 1]
        first = self.is_robot[g1] & self.is_obstacle[g2]
        second = self.is_robot[g2] & self.is_obstacle[g1]
        idx = np.flatnonzero(live & (first | second))
        dist = np.asarray(con.dist[:n])
        touching: dict[int, list[int]] = {}
        for k in idx[np.argsort(dist[idx], kind="stable")]:  # deepest contact first
            og = int(g2[k]) if first[k] else int(g1[k])
            touching.setdefault(og, []).append(int(k))
        m = self.model
        for og, ks in touching.items():
            if og in self._active:
                continue
            k = ks[0]
            rg = int(g1[k]) if first[k] else int(g2[k])
            bodies = []
            for kk in ks:
                b = m.body(int(m.geom_bodyid[int(g1[kk]) if first[kk] else int(g2[kk])])).name
                if b not in bodies:
                    bodies.append(b)
            pos = con.pos[k]
            new.append(
                CollisionEvent(
                    time=float(data.time),
                    body=bodies[0],
                    obstacle=m.geom(og).name,
                    position=(float(pos[0]), float(pos[1]), float(pos[2])),
                    robot_geom=rg,
                    obstacle_geom=og,
                    bodies=tuple(bodies),
                )
            )
        active = set(touching)
        self._active = active
        self.events.extend(new)
        return new
