"""Collisions and clearance: robot geoms touching obstacles or walls, as contact episodes, and
the smallest distance between the robot and any obstacle along a run.

A collision is one *contact episode* with one obstacle or wall geom: it begins at the first
physics step at which a robot geom touches it and ends once no robot geom has touched it for
``gap_s`` of sim time, so a flickering touch (contacts that break and re-form within a few
steps) is one event, however many robot parts take part. The event names the robot body of
the deepest first contact, lists every body that touched during the episode, and keeps its
duration and peak penetration. Contacts are sampled at the physics rate (``sample``, called
after each physics step) wherever a touch is possible before the next control step, and at
least once per control step (``update``).

Clearance (``min_clearance_m``) is exact: MuJoCo's ``mj_geomDistance`` between robot collision
geoms and the obstacles near the robot, once per control step, only for obstacles whose
bounding circle could beat the smallest distance seen so far (a cheap lower bound from the
trunk position rules out the rest). A touch is a negative clearance (minus its penetration).
Obstacles never closer than ``CLEARANCE_CAP_M`` leave it None.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.world import clearance_kernels as K

CLEARANCE_CAP_M = 1.0
"""Distances above this are not computed exactly (reported as None if nothing came closer)."""
REFRESH_STEPS = 10
"""Control steps between refreshes of the obstacles near enough to matter."""
REFRESH_MARGIN_M = 0.5
"""How far the robot may move between refreshes (0.5 m/s x 10 control steps of <= 0.04 s is
0.2 m; legs swing faster than the trunk moves but stay within the robot's reach)."""
NEAR_M = 0.15
"""Below this lower bound on the robot-obstacle distance, contacts are sampled every physics
step: no robot part moves 0.15 m within one control period (20-40 ms)."""
ACTIVE_M = 0.5
"""Obstacles whose lower bound on the distance to the robot is under this take part in
MuJoCo's collision detection; the others have their collision bits cleared until the robot
has moved ``ACTIVE_M / 2`` (``CollisionMonitor(cull_far=True)``)."""


@dataclass
class CollisionEvent:
    """One collision (contact episode) with one obstacle or wall."""

    time: float
    """Simulation time of the first physics step in contact, seconds."""
    body: str
    """Robot body of the deepest first contact (e.g. 'trunk', 'FR_hip')."""
    obstacle: str
    """Obstacle or wall geom name (e.g. 'cylinder_3', 'wall_north')."""
    position: tuple[float, float, float]
    """Deepest first contact point, world frame, metres."""
    robot_geom: int
    obstacle_geom: int
    bodies: tuple[str, ...] = ()
    """Every robot body that touched the obstacle during the episode."""
    duration_s: float = 0.0
    """Sim time from the first to the last physics step in contact, plus one step, seconds."""
    peak_penetration_m: float = 0.0
    """Deepest penetration during the episode (MuJoCo contact distance, sign flipped), m."""
    last_touch: float = field(default=0.0, repr=False)


class CollisionMonitor:
    """Counts contact episodes between the robot and the world's obstacles and walls, and
    tracks the robot's smallest clearance to them.

    model: the compiled world. obstacle_geoms: ids of obstacle/wall geoms (e.g.
    ``WorldInfo.obstacles``); by default every world-body geom in ``WORLD_GEOM_GROUP`` with
    the obstacle collision bit. robot_group: geom group of the robot (``ROBOT_GEOM_GROUP``).
    gap_s: sim time without contact that ends an episode. trunk_body: body whose position
    anchors the clearance lower bound (None: no clearance tracking). cull_far (with a trunk
    body): obstacles that no robot part can reach before the next refresh leave MuJoCo's
    collision detection (their ``geom_contype`` / ``geom_conaffinity`` are cleared in the
    model, restored once the robot comes within ``ACTIVE_M``). A far obstacle yields no
    contact either way, and MuJoCo keeps the order of the contacts it finds, so the physics
    is bit-identical; every step pays only for the obstacles near the robot (45 cylinders
    make a legged step ~18 % dearer: ``python -m scripts.collision_cost``). The model's bits are
    restored by ``restore_collisions``; call ``update`` every control step, as the runner does.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        obstacle_geoms: Iterable[int] | None = None,
        robot_group: int = C.ROBOT_GEOM_GROUP,
        gap_s: float = 0.2,
        trunk_body: int | None = None,
        cull_far: bool = False,
    ) -> None:
        self.model = model
        self.gap_s = gap_s
        self.dt = float(model.opt.timestep)
        self.is_robot = np.asarray(model.geom_group == robot_group)
        if obstacle_geoms is None:
            self.is_obstacle = (
                (model.geom_group == C.WORLD_GEOM_GROUP)
                & (model.geom_bodyid == 0)
                & ((model.geom_contype & C.BIT_OBSTACLE) != 0)
            )
        else:
            self.is_obstacle = np.zeros(model.ngeom, dtype=bool)
            ids = np.fromiter(obstacle_geoms, dtype=np.int64)
            self.is_obstacle[ids] = True
        pair = self.is_robot[:, None] & self.is_obstacle[None, :]
        self._pair = pair | pair.T  # (ngeom, ngeom): a robot-obstacle pair, either order
        self.events: list[CollisionEvent] = []
        self._open: dict[int, CollisionEvent] = {}
        self._new: list[CollisionEvent] = []
        self._touching = False
        self._last_sample = -1.0
        self.trunk = trunk_body
        self.min_clearance: float | None = None
        self._robot_geoms = np.flatnonzero(
            self.is_robot & ((model.geom_conaffinity & C.BIT_OBSTACLE) != 0))
        self._obstacles = np.flatnonzero(self.is_obstacle)
        self._obs_set = frozenset(self._obstacles.tolist())
        # Bounding radius of the robot's collision geoms around the trunk, with the legs
        # stretched: body sizes from the model, a generous fixed 0.1 m margin for leg swing.
        self._robot_radius = 0.0
        self._near = True
        self._fromto = np.zeros(6)
        self._local: np.ndarray | None = None
        self._since_refresh = 0
        self._ref_lb = np.inf
        self._ref_xy = (0.0, 0.0)
        self.cull_far = cull_far and trunk_body is not None
        self._bits = (model.geom_contype[self._obstacles].copy(),
                      model.geom_conaffinity[self._obstacles].copy())
        self._act_xy: tuple[float, float] | None = None

    def _init_radius(self, data: mujoco.MjData) -> None:
        xy = data.geom_xpos[self._robot_geoms, :2] - data.xpos[self.trunk, :2]
        reach = np.hypot(xy[:, 0], xy[:, 1]) + self.model.geom_rbound[self._robot_geoms]
        self._robot_radius = float(reach.max()) + 0.1

    @property
    def count(self) -> int:
        """Number of collision events (contact episodes) so far."""
        return len(self.events)

    @property
    def in_contact(self) -> bool:
        """Whether any robot part touched an obstacle at the last sample."""
        return self._touching

    @property
    def wants_every_step(self) -> bool:
        """Whether a touch is possible before the next control step, so that the walker
        should call ``after_physics_step`` after every physics step (``Walker.physics_hooks``)."""
        return self._near

    def after_physics_step(self, data: mujoco.MjData) -> None:
        """The walker's physics-rate hook: one contact sample."""
        self.sample(data)

    def reset(self) -> None:
        """Forget all events, the current contacts and the clearance."""
        self.events.clear()
        self._open.clear()
        self._new.clear()
        self._touching = False
        self.min_clearance = None
        self._near = True
        self._last_sample = -1.0
        self._local = None
        self.restore_collisions()

    def restore_collisions(self) -> None:
        """Every obstacle back in MuJoCo's collision detection (undoes ``cull_far``)."""
        self.model.geom_contype[self._obstacles] = self._bits[0]
        self.model.geom_conaffinity[self._obstacles] = self._bits[1]
        self._act_xy = None

    def sample(self, data: mujoco.MjData) -> None:
        """Read ``data.contact`` after a physics step: open, extend or close episodes."""
        t = self._last_sample = float(data.time)
        n = data.ncon
        touching: dict[int, list[int]] = {}
        if n:
            con = data.contact
            geom = con.geom[:n]
            # Most steps (feet on the floor) end here: no obstacle geom in any contact.
            hit = (None if self._obs_set.isdisjoint(geom.ravel().tolist())
                   else self._pair[geom[:, 0], geom[:, 1]])
            if hit is not None and hit.any():
                g1, g2 = geom[:, 0], geom[:, 1]
                first = self.is_robot[g1] & self.is_obstacle[g2]
                idx = np.flatnonzero(hit & (con.exclude[:n] == 0))
                dist = con.dist[:n]
                for k in idx[np.argsort(dist[idx], kind="stable")]:  # deepest contact first
                    og = int(g2[k]) if first[k] else int(g1[k])
                    touching.setdefault(og, []).append(int(k))
                if idx.size:
                    deepest = float(dist[idx].min())
                    if self.min_clearance is None or deepest < self.min_clearance:
                        self.min_clearance = deepest
        self._touching = bool(touching)
        if self._open:
            for og in [og for og, e in self._open.items()
                       if og not in touching and t - e.last_touch >= self.gap_s - 1e-9]:
                del self._open[og]
        m = self.model
        for og, ks in touching.items():
            dist = data.contact.dist
            bodies = []
            for kk in ks:
                a, b = data.contact.geom[kk]
                rg = int(a) if self.is_robot[a] else int(b)
                name = m.body(int(m.geom_bodyid[rg])).name
                if name not in bodies:
                    bodies.append(name)
            pen = -float(dist[ks[0]])
            ev = self._open.get(og)
            if ev is None:
                k = ks[0]
                a, b = data.contact.geom[k]
                rg = int(a) if self.is_robot[a] else int(b)
                pos = data.contact.pos[k]
                ev = CollisionEvent(time=t, body=bodies[0], obstacle=m.geom(og).name,
                                    position=(float(pos[0]), float(pos[1]), float(pos[2])),
                                    robot_geom=rg, obstacle_geom=og, bodies=tuple(bodies),
                                    peak_penetration_m=max(pen, 0.0), last_touch=t)
                self._open[og] = ev
                self.events.append(ev)
                self._new.append(ev)
            else:
                ev.bodies = ev.bodies + tuple(b for b in bodies if b not in ev.bodies)
                ev.peak_penetration_m = max(ev.peak_penetration_m, pen)
                ev.last_touch = t
            ev.duration_s = ev.last_touch - ev.time + self.dt

    def update(self, data: mujoco.MjData) -> list[CollisionEvent]:
        """Once per control step: a contact sample (if the physics-rate hook did not take
        one), the clearance, and the events that began since the last update."""
        if data.time != self._last_sample:
            self.sample(data)
        if self.trunk is not None:
            x, y = self._clearance(data)
            if self.cull_far:
                self._cull(x, y)
        new, self._new = self._new, []
        return new

    def _cull(self, x: float, y: float) -> None:
        """Refresh the obstacles in collision detection once the trunk has moved ACTIVE_M / 2
        since the last refresh: an obstacle left out had a lower bound of at least ACTIVE_M on
        its distance to every robot part, so it stays out of reach (>= ACTIVE_M / 2 minus one
        control step's travel, a few cm) until the next control step refreshes."""
        if self._act_xy is not None and (
                math.hypot(x - self._act_xy[0], y - self._act_xy[1]) < 0.5 * ACTIVE_M):
            return
        if K.ENABLED:
            lower = K.trunk_bounds(x, y, self._all_obs, self._obs_xy, self._obs_half,
                                   self._obs_radius, self._obs_is_box, self._robot_radius)
        else:
            lower = self._lower_bounds(np.array([[x, y]]))[0] - self._robot_radius
        far = lower >= ACTIVE_M
        self.model.geom_contype[self._obstacles] = np.where(far, 0, self._bits[0])
        self.model.geom_conaffinity[self._obstacles] = np.where(far, 0, self._bits[1])
        self._act_xy = (x, y)

    def _lower_bounds(self, points: np.ndarray, which: np.ndarray | None = None) -> np.ndarray:
        """(len(points), n_obstacles) lower bounds on the horizontal distance from each point
        to each obstacle's surface: exact for upright cylinders and axis-aligned boxes (the
        arenas' obstacles and walls), the bounding sphere otherwise."""
        sel = slice(None) if which is None else which
        d = points[:, None, :] - self._obs_xy[None, sel, :]
        box = np.maximum(np.abs(d) - self._obs_half[None, sel, :], 0.0)
        out = np.hypot(d[..., 0], d[..., 1]) - self._obs_radius[None, sel]
        return np.where(self._obs_is_box[None, sel], np.hypot(box[..., 0], box[..., 1]), out)

    def _clearance(self, data: mujoco.MjData) -> tuple[float, float]:
        """Update ``min_clearance``; returns the trunk's (x, y)."""
        if not self._robot_radius:
            self._init_radius(data)
            m, obs = self.model, self._obstacles
            self._obs_xy = data.geom_xpos[obs, :2].copy()  # static world geoms
            self._obs_is_box = m.geom_type[obs] == mujoco.mjtGeom.mjGEOM_BOX
            self._obs_half = np.where(self._obs_is_box[:, None], m.geom_size[obs, :2], 0.0)
            self._obs_radius = np.where(
                m.geom_type[obs] == mujoco.mjtGeom.mjGEOM_CYLINDER, m.geom_size[obs, 0],
                np.where(self._obs_is_box, 0.0, m.geom_rbound[obs]))
            self._all_obs = np.arange(len(obs), dtype=np.int64)
            self._rg_rbound = m.geom_rbound[self._robot_geoms].copy()
            gt = m.geom_type[obs]  # vertical extents: a table top above the body is far
            ext = np.where(self._obs_is_box, m.geom_size[obs, 2], np.where(
                gt == mujoco.mjtGeom.mjGEOM_CYLINDER, m.geom_size[obs, 1], m.geom_rbound[obs]))
            z = data.geom_xpos[obs, 2]
            self._obs_z = (z - ext, z + ext)
            self._raised = bool(np.any(z - ext > 1e-6))  # only then can the gap bound help
        trunk = data.xpos[self.trunk, None, :2]
        tx, ty = trunk[0].tolist()
        self._since_refresh += 1
        if self._since_refresh >= REFRESH_STEPS or self._local is None:
            # Obstacles that could come within the cap before the next refresh, and the
            # whole robot's distance bound to them (trunk distance minus the robot's reach).
            if K.ENABLED:
                lower = K.trunk_bounds(tx, ty, self._all_obs,
                                       self._obs_xy, self._obs_half, self._obs_radius,
                                       self._obs_is_box, self._robot_radius)
            else:
                lower = self._lower_bounds(trunk)[0] - self._robot_radius
            self._local = np.flatnonzero(lower < CLEARANCE_CAP_M + REFRESH_MARGIN_M)
            self._ref_lb = float(lower[self._local].min()) if self._local.size else np.inf
            self._ref_xy = (tx, ty)
            self._since_refresh = 0
        # Since the refresh the trunk moved by moved: no obstacle got closer than that.
        moved = math.hypot(tx - self._ref_xy[0], ty - self._ref_xy[1])
        bound = self._ref_lb - moved
        self._near = bound < NEAR_M  # decides the contact sampling rate
        best = CLEARANCE_CAP_M if self.min_clearance is None else self.min_clearance
        if bound >= best:
            return tx, ty
        # Robot geom i, obstacle k (index into the obstacle list), lower bound: the pairs
        # whose bound could beat the best so far, likeliest first.
        rg = self._robot_geoms
        if K.ENABLED:  # one compiled pass (``clearance_kernels``)
            ii, kl, bounds = K.candidate_pairs(
                tx, ty, self._local, data.geom_xpos[rg, :2],
                self._rg_rbound, self._obs_xy, self._obs_half, self._obs_radius,
                self._obs_is_box, self._robot_radius, best)
            kk = self._local[kl]
        else:
            lower = self._lower_bounds(trunk, self._local)[0] - self._robot_radius
            near = self._local[lower < best]
            pair = self._lower_bounds(data.geom_xpos[rg, :2], near) - self._rg_rbound[:, None]
            cand = np.argwhere(pair < best)
            cand = cand[np.argsort(pair[cand[:, 0], cand[:, 1]])]
            ii, kk, bounds = cand[:, 0], near[cand[:, 1]], pair[cand[:, 0], cand[:, 1]]
        if self._raised and len(ii):  # the vertical gap too: sqrt(horizontal^2 + vertical^2)
            gz, gr = data.geom_xpos[rg[ii], 2], self._rg_rbound[ii]
            vz = np.maximum(0.0, np.maximum(self._obs_z[0][kk] - (gz + gr),
                                            (gz - gr) - self._obs_z[1][kk]))
            bounds = np.where(vz > 0, np.hypot(np.maximum(bounds, 0.0), vz), bounds)
            order = np.argsort(bounds, kind="stable")
            ii, kk, bounds = ii[order], kk[order], bounds[order]
        m, cap, obs = self.model, min(best, CLEARANCE_CAP_M), self._obstacles
        for i, k, b in zip(ii.tolist(), kk.tolist(), bounds.tolist(), strict=True):
            if b >= cap:
                break
            cap = min(cap, mujoco.mj_geomDistance(m, data, int(rg[i]), int(obs[k]), cap,
                                                  self._fromto))
        if cap < best or (self.min_clearance is None and cap < CLEARANCE_CAP_M):
            self.min_clearance = float(cap)
        return tx, ty
