"""Rerun recordings of physics runs: the recorder (with ``blueprint``, the viewer layout, and
``readback``, reading a summary back, the only modules that import rerun).

Entity paths follow the frame tree (world frame: x east, y north, z up, metres):

* ``world/arena/floor|walls|cylinders|boxes``: static geometry as built (the ground's mesh on
  uneven terrain).
* ``world/robot/bodies/boxes|capsules|spheres|cylinders``: the robot's MuJoCo geoms at their
  world poses, logged at the scenario's body pose rate on ``sim_time``; a rigid robot
  (planar) has them once, static, in the trunk's frame at ``world/robot/trunk/bodies/...``.
* ``world/robot/lidar``: hit points of each scan; ``world/robot/trajectory``: the trunk path.
* ``decisions``, ``world/robot/trunk``, ``events``: data for reading back (``record_data``).
* ``world/map``: known-occupied cells (boxes); ``world/frontiers``: frontier cell centres.
* ``world/graph/nodes|edges``: the exploration graph; edge colour and width show the GATv2
  attention weight alpha (last layer, mean over heads) when the explorer is a GNN.
* ``world/collisions``: contact point of every collision so far.
* ``world/path``: the waypoint cells visited; ``world/decision/a_pi|a_sigma``: the proposed
  and the filtered move (a_pi red when the filter intervened); ``world/interventions``.
* ``map/occupancy``: the agent's map as a segmentation image (row 0 at the top = north).
* ``policy/probs``: the explorer's action probabilities (BarChart, index = action).
* ``metrics/coverage|interventions|collisions|decisions``: time series (Scalars).
* ``scenario``: the scenario file text; ``summary``: the run's summary JSON (static), read
  back by ``read_summary``.

Timelines: ``sim_time`` (duration, seconds of simulated time) and ``decision`` (sequence).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import rerun as rr

from trailblaze import console
from trailblaze.policy.mapping.actions import ACTIONS
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, GridSpec
from trailblaze.sim.recording import entities as rd
from trailblaze.sim.recording.blueprint import (
    APPLICATION_ID,
    SCENARIO_ENTITY,
    SUMMARY_ENTITY,
    blueprint,
)
from trailblaze.sim.recording.entities import RobotGeoms, log_event, send_trunk, thin
from trailblaze.sim.recording.reader import read_summary

__all__ = ["APPLICATION_ID", "SCENARIO_ENTITY", "SUMMARY_ENTITY", "Recorder",
           "RobotGeoms", "blueprint", "read_summary"]

log = console.logger(__name__)
_FLOOR_RGB = (200, 200, 190)
_OBSTACLE_RGB = (140, 115, 90)
_WALL_RGB = (150, 150, 165)
_ROBOT_RGB = (60, 90, 160)
_GRAPH_Z = 0.15  # m: height at which the map overlays are drawn
# Segmentation classes of the map image.
_CLS_UNKNOWN, _CLS_FREE, _CLS_OCCUPIED, _CLS_FRONTIER, _CLS_AGENT = range(5)
_rgb, _quat_xyzw = rd.rgb, rd.quat_xyzw


class Recorder:
    """Writes one run to an .rrd file; ``close`` flushes it so the file verifies."""

    active = True
    """A recording is being written (``null.NullRecorder``: False)."""

    def __init__(self, path: str | Path, recording_id: str | None = None,
                 live: str | None = None) -> None:
        """``live``: also stream to the Rerun gRPC server at this URL, the file still whole."""
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
        self.live = live
        if live is None:
            self.rec.save(str(self.path), default_blueprint=blueprint())
        else:
            self.rec.set_sinks(rr.FileSink(str(self.path)), rr.GrpcSink(live),
                               default_blueprint=blueprint())
        self._decision, self._sim_time, self._synced, self._closed = 0, 0.0, False, False
        self._occ_key: bytes | None = None
        self._trail, self._scalars = rd.Trail(), rd.ScalarColumns()
        self._cols, self._flush = rd.ArchetypeColumns(), rd.FlushClock()
        self._geoms: RobotGeoms | None = None
        self._poses: list[tuple[float, int, np.ndarray, np.ndarray]] = []
        self._trunk: list[tuple[float, int, np.ndarray, np.ndarray]] = []

    def _add(self, entity: str, arch: type, **fields: object) -> None:
        self._cols.add(entity, arch, self._sim_time, self._decision, **fields)

    # ------------------------------------------------------------------ time
    def set_time(self, sim_time_s: float, decision: int) -> None:
        """Set both timelines for what is logged next (the stream's, only before a ``log``:
        buffered rows carry their own time)."""
        self._sim_time, self._decision, self._synced = float(sim_time_s), int(decision), False

    def _now(self) -> rr.RecordingStream:
        """The stream with its timelines at the current time (for a ``log`` call)."""
        if not self._synced:
            self.rec.set_time("sim_time", duration=self._sim_time)
            self.rec.set_time("decision", sequence=self._decision)
            self._synced = True
        return self.rec

    # ------------------------------------------------------------------ static content
    def log_text(self, entity: str, text: str, markdown: bool = False) -> None:
        """A static text document."""
        media = rr.MediaType.MARKDOWN if markdown else rr.MediaType.TEXT
        self.rec.log(entity, rr.TextDocument(text, media_type=media), static=True)

    def log_arena(self, size_m: tuple[float, float], cylinders: np.ndarray, boxes: np.ndarray,
                  walls: np.ndarray | None, ground: Any = None, *,
                  box_rgba: np.ndarray | None = None, tops: np.ndarray | None = None,
                  holes: np.ndarray | None = None) -> None:
        """Floor (``ground``: a ``terrain.Ground`` drawn as its mesh; None: the plane z = 0),
        obstacles and walls where they stand (``Arena.placed``: cylinders (n, 5) x, y, radius,
        centre z, half height; boxes and walls centre xyz + half sizes), all static;
        ``box_rgba``: a colour (0-255) per box (indoor materials), ``tops``: table tops and
        seats (k, 6), ``world/arena/furniture``."""
        w, h = size_m
        rec = self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        if ground is None or ground.kind == "flat":
            floor: Any = rr.Boxes3D(centers=[[w / 2, h / 2, -0.005]],
                                    half_sizes=[[w / 2, h / 2, 0.005]], colors=[_FLOOR_RGB],
                                    fill_mode="solid")
        else:  # shaded by height, so relief shows without lighting
            verts, tris = ground.surface()
            z = verts[:, 2]
            shade = 0.75 + 0.25 * (z - z.min()) / max(float(np.ptp(z)), 1e-9)
            floor = rr.Mesh3D(vertex_positions=verts, triangle_indices=tris,
                              vertex_colors=(np.outer(shade, _FLOOR_RGB)).astype(np.uint8))
        rec.log("world/arena/floor", floor, static=True)
        if len(cylinders):
            c = np.asarray(cylinders, dtype=float)
            rec.log("world/arena/cylinders",
                    rr.Cylinders3D(lengths=2 * c[:, 4], radii=c[:, 2], centers=c[:, [0, 1, 3]],
                                   colors=[_OBSTACLE_RGB], fill_mode="solid"), static=True)
        for path, b, rgb in (("world/arena/boxes", boxes, _OBSTACLE_RGB),
                             ("world/arena/walls", walls, _WALL_RGB),
                             ("world/arena/furniture", tops, _OBSTACLE_RGB)):
            if b is not None and len(b):
                b = np.asarray(b, dtype=float)
                colors = box_rgba if box_rgba is not None and path.endswith("boxes") else [rgb]
                rec.log(path, rr.Boxes3D(centers=b[:, :3], half_sizes=b[:, 3:6], colors=colors,
                                         fill_mode="solid"), static=True)
        if holes is not None and len(holes):  # drop-offs (cx, cy, hx, hy): black on the floor
            h = np.asarray(holes, dtype=float)
            rec.log("world/arena/dropoff", rr.Boxes3D(
                centers=np.column_stack([h[:, :2], np.full(len(h), 0.002)]),
                half_sizes=np.column_stack([h[:, 2:4], np.full(len(h), 0.002)]),
                colors=[(10, 10, 10)], fill_mode="solid"), static=True)

    def log_people(self, xy: np.ndarray, radius: float, height: float) -> None:
        """The walking people now (``world/people``: a cylinder each)."""
        n = len(xy)
        centres = np.column_stack([xy, np.full(n, height / 2)])
        self.rec.log("world/people", rr.Cylinders3D(
            lengths=np.full(n, height), radii=np.full(n, radius), centers=centres,
            colors=[(215, 90, 50)], fill_mode="solid"))

    def log_map_legend(self) -> None:
        """Class colours of the map image (static)."""
        self.rec.log(
            "map",
            rr.AnnotationContext(
                [
                    (_CLS_UNKNOWN, "unknown", (90, 90, 90)),
                    (_CLS_FREE, "free", (235, 235, 235)),
                    (_CLS_OCCUPIED, "occupied", (20, 20, 20)),
                    (_CLS_FRONTIER, "frontier", (40, 170, 230)),
                    (_CLS_AGENT, "agent", (230, 60, 40)),
                ]
            ),
            static=True,
        )

    # ------------------------------------------------------------------ per control step
    def log_robot(self, data: mujoco.MjData, geoms: RobotGeoms) -> None:
        """Buffer the robot's geom poses now (call at the body pose rate); sizes and colours
        are logged once (static), the poses sent in columns by ``flush_robot`` (every
        FLUSH_DECISIONS decisions, on close)."""
        if self._geoms is None:
            self._geoms = geoms
            self._log_robot_static(geoms, data)
        if geoms.rigid:  # drawn once in the trunk's frame: the trunk poses move them
            return
        g = geoms.all  # quaternions and capsule starts: per flush, over all poses at once
        self._poses.append((self._sim_time, self._decision, data.geom_xpos[g],
                            data.geom_xmat[g]))

    def _log_robot_static(self, geoms: RobotGeoms, data: mujoco.MjData) -> None:
        size, rec = geoms.size, self.rec
        base, at = "world/robot/bodies", rd.trunk_frame_poses(geoms, data)
        if geoms.rigid:  # every geom welded to the trunk (planar): under its transform
            base = rd.TRUNK_ENTITY + "/bodies"
        if len(geoms.boxes):
            rec.log(f"{base}/boxes", rr.Boxes3D.from_fields(
                half_sizes=size[geoms.boxes], colors=[_ROBOT_RGB], fill_mode="solid",
                **at.get("boxes", {})), static=True)
        if len(geoms.capsules):
            g = geoms.capsules
            rec.log(f"{base}/capsules", rr.Capsules3D.from_fields(
                lengths=2 * size[g, 1], radii=size[g, 0], colors=[_ROBOT_RGB],
                **at.get("capsules", {})), static=True)
        if len(geoms.spheres):
            g = geoms.spheres
            rec.log(f"{base}/spheres", rr.Ellipsoids3D.from_fields(
                half_sizes=np.repeat(size[g, :1], 3, axis=1), colors=[(40, 40, 40)],
                fill_mode="solid", **at.get("spheres", {})), static=True)
        if len(geoms.cylinders):
            g = geoms.cylinders
            rec.log(f"{base}/cylinders", rr.Cylinders3D.from_fields(
                lengths=2 * size[g, 1], radii=size[g, 0], colors=[_ROBOT_RGB],
                fill_mode="solid", **at.get("cylinders", {})), static=True)

    def flush_robot(self) -> None:
        """Send the buffered metrics, overlays, body and trunk poses as columns."""
        self._flush.reset()
        self._scalars.send(self.rec)
        self._cols.send(self.rec)
        if self._trunk:
            tr, self._trunk = self._trunk, []
            send_trunk(self.rec, [rd.sim_time_column([p[0] for p in tr]),
                                  rr.TimeColumn("decision", sequence=[p[1] for p in tr])],
                       np.array([p[2] for p in tr]), np.array([p[3] for p in tr]))
        if not self._poses or self._geoms is None:
            return
        geoms, poses = self._geoms, self._poses
        self._poses = []
        idx = [rd.sim_time_column([p[0] for p in poses]),
               rr.TimeColumn("decision", sequence=[p[1] for p in poses])]
        pos = np.stack([p[2] for p in poses])  # (T, n_all, 3)
        xmat = np.stack([p[3] for p in poses])  # (T, n_all, 9)
        t, n_all = pos.shape[:2]
        quat = _quat_xyzw(xmat.reshape(-1, 9)).reshape(t, n_all, 4)
        kc = np.searchsorted(geoms.all, geoms.capsules)
        # Rerun capsules start at their origin and extend along +z; MuJoCo's are centred.
        start = pos[:, kc] - xmat[:, kc].reshape(t, -1, 3, 3)[..., 2] * geoms.size[
            geoms.capsules, 1][:, None]

        for name, g, arch in (("boxes", geoms.boxes, rr.Boxes3D),
                              ("spheres", geoms.spheres, rr.Ellipsoids3D),
                              ("cylinders", geoms.cylinders, rr.Cylinders3D),
                              ("capsules", geoms.capsules, rr.Capsules3D)):
            n = len(g)
            if not n:
                continue
            k = np.searchsorted(geoms.all, g)  # rows of these geoms in the buffered arrays
            if name == "capsules":
                cols = arch.columns(translations=start.reshape(-1, 3),
                                    quaternions=quat[:, k].reshape(-1, 4))
            elif name == "spheres":
                cols = arch.columns(centers=pos[:, k].reshape(-1, 3))
            else:
                cols = arch.columns(centers=pos[:, k].reshape(-1, 3),
                                    quaternions=quat[:, k].reshape(-1, 4))
            self.rec.send_columns(f"world/robot/bodies/{name}", indexes=idx,
                                  columns=cols.partition(lengths=[n] * t))

    def add_trail_point(self, xyz: np.ndarray, quat_wxyz: np.ndarray) -> None:
        """Remember a trunk pose: the trajectory strip (logged with each decision), the trunk
        pose columns (sent with the body poses)."""
        p, (w, x, y, z) = np.asarray(xyz, float).tolist(), np.asarray(quat_wxyz, float).tolist()
        self._trail.append(p)  # plain floats: copies of MuJoCo's rows, stacked at the flush
        self._trunk.append((self._sim_time, self._decision, p, [x, y, z, w]))

    def log_event(self, kind: str, text: str, **fields: object) -> None:
        """An event at the current time (``record_data.log_event``; kinds: EVENT_LEVELS)."""
        log_event(self._now(), kind, text, self._decision, **fields)  # type: ignore[arg-type]

    # ------------------------------------------------------------------ per scan / decision
    def log_scan(self, origin_xyz: np.ndarray, points_xy: np.ndarray, hits: np.ndarray) -> None:
        """LiDAR hit points (world metres) at the scan plane height."""
        p = np.asarray(points_xy)[np.asarray(hits)]
        z = np.full((len(p), 1), float(origin_xyz[2]))
        self._add("world/robot/lidar", rr.Points3D, positions=np.hstack([p, z]),
                  colors=_rgb((230, 40, 40)), radii=np.array([0.02]))

    def log_map(self, grid: GridSpec, state: np.ndarray, frontier: np.ndarray,
                cell: tuple[int, int]) -> None:
        """The agent's map: image (north up), known-occupied cells in 3D, frontiers."""
        seg = np.full(state.shape, _CLS_UNKNOWN, dtype=np.uint8)
        seg[state == FREE] = _CLS_FREE
        seg[state == OCCUPIED] = _CLS_OCCUPIED
        seg[frontier] = _CLS_FRONTIER
        seg[cell] = _CLS_AGENT
        self._add("map/occupancy", rr.SegmentationImage, buffer=np.flipud(seg).reshape(1, -1),
                  format=[rr.components.ImageFormat(width=seg.shape[1], height=seg.shape[0],
                                                    channel_datatype=rr.ChannelDatatype.U8)])
        occ = state == OCCUPIED
        key = np.packbits(occ).tobytes()
        if key != self._occ_key:
            self._occ_key = key
            ij = np.argwhere(occ)
            c = grid.cell_center(ij[:, 0], ij[:, 1]).reshape(-1, 2)
            r = grid.resolution / 2
            self._add("world/map", rr.Boxes3D, centers=np.column_stack([c, np.full(len(c), 0.01)]),
                      half_sizes=np.array([[r * 0.95, r * 0.95, 0.01]]),
                      colors=_rgb((30, 30, 30)), fill_mode=["solid"])
        fc = np.argwhere(frontier)
        fxy = grid.cell_center(fc[:, 0], fc[:, 1]).reshape(-1, 2)
        self._add("world/frontiers", rr.Points3D,
                  positions=np.column_stack([fxy, np.full(len(fxy), _GRAPH_Z)]),
                  colors=_rgb((40, 170, 230)), radii=np.array([0.08 * grid.resolution]))

    def log_graph(self, grid: GridSpec, node_cells: np.ndarray, edge_index: np.ndarray,
                  alpha: np.ndarray | None) -> None:
        """Exploration graph; with ``alpha`` (E,) in [0, 1] edges are coloured/sized by it."""
        xy = grid.cell_center(node_cells[:, 0], node_cells[:, 1]).reshape(-1, 2)
        xyz = np.column_stack([xy, np.full(len(xy), _GRAPH_Z)])
        n_wp = min(9, len(xyz))
        colors = np.tile(np.array([[40, 170, 230]], np.uint8), (len(xyz), 1))
        colors[:n_wp] = (250, 160, 30)
        self._add("world/graph/nodes", rr.Points3D, positions=xyz, colors=colors,
                  radii=np.array([0.06 * grid.resolution]))
        ei = np.asarray(edge_index, dtype=np.int64).reshape(2, -1)
        strips = np.stack([xyz[ei[0]], xyz[ei[1]]], axis=1)  # (E, 2, 3): the fast path
        if alpha is None:
            self._add("world/graph/edges", rr.LineStrips3D, strips=strips,
                      colors=_rgb((150, 150, 150)), radii=np.array([0.01]))
            return
        a = np.clip(np.asarray(alpha, dtype=float).reshape(-1), 0.0, 1.0)
        col = np.column_stack([255 * a, 60 + 0 * a, 255 * (1 - a)]).astype(np.uint8)
        self._add("world/graph/edges", rr.LineStrips3D, strips=strips, colors=col,
                  radii=0.005 + 0.04 * a)

    def log_decision(self, grid: GridSpec, cell: tuple[int, int], a_pi: int, a_sigma: int,
                     path_cells: list[tuple[int, int]], probs: np.ndarray | None) -> None:
        """a_pi / a_sigma arrows from the agent's cell, the waypoint path, probabilities."""
        o = grid.cell_center(*cell)
        start = np.array([[o[0], o[1], _GRAPH_Z + 0.05]])
        res = grid.resolution

        def vec(a: int) -> np.ndarray:
            di, dj = ACTIONS[a]
            return np.array([[float(dj) * res * 0.9, float(di) * res * 0.9, 0.0]])

        self._add(rd.DECISIONS_ENTITY, rr.AnyValues, **rd.decision_record(
            self._decision + 1, cell, a_pi, a_sigma))
        intervened = a_pi != a_sigma
        self._add("world/decision/a_pi", rr.Arrows3D, origins=start, vectors=vec(a_pi),
                  colors=_rgb((230, 40, 40) if intervened else (250, 160, 30)),
                  radii=np.array([0.03]), labels=["a_pi (filtered)" if intervened else "a_pi"])
        self._add("world/decision/a_sigma", rr.Arrows3D, origins=start, vectors=vec(a_sigma),
                  colors=_rgb((40, 200, 80)), radii=np.array([0.04]), labels=["a_sigma"])
        if intervened:
            self._add("world/interventions", rr.Points3D, positions=start,
                      colors=_rgb((230, 40, 40)), radii=np.array([0.12 * res]))
        if path_cells:
            p = thin(np.asarray(path_cells))
            pxy = grid.cell_center(p[:, 0], p[:, 1]).reshape(-1, 2)
            self._add("world/path", rr.LineStrips3D,
                      strips=[np.column_stack([pxy, np.full(len(pxy), _GRAPH_Z)])],
                      colors=_rgb((250, 160, 30)), radii=np.array([0.03]))
        if len(self._trail) > 1:
            self._add("world/robot/trajectory", rr.LineStrips3D,
                      strips=[thin(self._trail.array()).copy()], colors=_rgb((60, 90, 160)),
                      radii=np.array([0.015]))
        if probs is not None:
            self._add("policy/probs", rd.BarChartRows, values=np.asarray(probs, float)[None])
        if self._flush.due(self._decision):
            self.flush_robot()

    def log_collisions(self, points_xyz: np.ndarray) -> None:
        """Every collision so far at its deepest contact point (world metres)."""
        self._now().log("world/collisions", rr.Points3D(np.asarray(points_xyz).reshape(-1, 3),
                                                     colors=[(255, 0, 200)], radii=0.06))

    def log_metrics(self, **values: float) -> None:
        """One Scalars sample per keyword at ``metrics/<name>`` (sent with ``flush_robot``)."""
        for name, v in values.items():
            self._scalars.add(f"metrics/{name}", self._sim_time, self._decision, float(v))

    def log_summary(self, summary: dict[str, Any]) -> None:
        """The run's summary as static JSON text at ``summary`` (what ``inspect`` reads), after
        the buffered columns: a file cut short loses the summary before any decision."""
        self.flush_robot()
        self.log_text(SUMMARY_ENTITY, json.dumps(summary, indent=2))

    def close(self) -> None:
        """Flush everything to the file and close the sink (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self.flush_robot()
        try:
            self.rec.flush()
        except RuntimeError as err:  # only the live sink can fail: the file sink has it all
            if self.live is None:
                raise
            log.warning(f"live stream to {self.live} lost ({str(err).splitlines()[0]}); the "
                        f"recording {self.path} is complete")
        self.rec.disconnect()

