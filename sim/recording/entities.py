"""The recording's data entities, logged for reading back (``trailblaze inspect --export``):
one record per decision, the trunk pose at the body pose rate, and the run's events.

* ``decisions`` (AnyValues, at the decision's time): ``number`` (the decision, 1-based; not
  ``decision``, the timeline's name), ``cell`` (i, j), ``a_pi``, ``a_sigma`` (action
  indices, ``policy.mapping.actions``).
* ``world/robot/trunk`` (Transform3D columns): the trunk body's position and orientation.
* ``events`` (TextLog with a level, plus AnyValues ``kind``, ``number`` (the decision), ``body``,
  ``obstacle``, ``position``, ``detail``), at the event's time on both timelines: collisions
  (WARN), move timeouts (WARN), falls (ERROR, the text naming the cause), stuck (WARN, where
  it was declared). The viewer's ``events`` log jumps there on click.
* ``metrics/frontiers``: the frontier cell count after each scan (with the other metrics).
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import mujoco
import numpy as np
import pyarrow as pa
import rerun as rr

DECISIONS_ENTITY = "decisions"
TRUNK_ENTITY = "world/robot/trunk"
EVENTS_ENTITY = "events"
EVENT_LEVELS = {"collision": rr.TextLogLevel.WARN, "timeout": rr.TextLogLevel.WARN,
                "fall": rr.TextLogLevel.ERROR, "stuck": rr.TextLogLevel.WARN,
                "dropoff": rr.TextLogLevel.ERROR}
"""Event kinds and their TextLog level."""


def log_decision_record(stream: rr.RecordingStream, decision: int, cell: tuple[int, int],
                        a_pi: int, a_sigma: int) -> None:
    """One row of the decision table (a few integers)."""
    stream.log(DECISIONS_ENTITY, rr.AnyValues(
        number=np.int64(decision), cell=np.asarray(cell, dtype=np.int64),
        a_pi=np.int64(a_pi), a_sigma=np.int64(a_sigma)))


def decision_record(decision: int, cell: tuple[int, int], a_pi: int, a_sigma: int
                    ) -> dict[str, np.ndarray]:
    """One row of the decision table as batches (``ArchetypeColumns`` rows of AnyValues): the
    values and types of ``log_decision_record``'s."""
    return {"number": np.array([decision], np.int64), "cell": np.asarray(cell, np.int64),
            "a_pi": np.array([a_pi], np.int64), "a_sigma": np.array([a_sigma], np.int64)}


def log_event(stream: rr.RecordingStream, kind: str, text: str, decision: int, *,
              body: str = "", obstacle: str = "",
              position: Sequence[float] | None = None, detail: str = "") -> None:
    """One event as a levelled text line with its fields alongside."""
    pos = np.asarray(position if position is not None else [np.nan] * 3, dtype=np.float64)
    stream.log(EVENTS_ENTITY, rr.TextLog(text, level=EVENT_LEVELS[kind]), rr.AnyValues(
        kind=kind, number=np.int64(decision), body=body, obstacle=obstacle, position=pos,
        detail=detail))


def send_trunk(stream: rr.RecordingStream, indexes: list[rr.TimeColumn], pos: np.ndarray,
               quat_xyzw: np.ndarray) -> None:
    """The trunk's buffered poses ((T, 3) world metres, (T, 4) quaternions) as columns."""
    stream.send_columns(TRUNK_ENTITY, indexes=indexes, columns=rr.Transform3D.columns(
        translation=pos, quaternion=quat_xyzw))


class RobotGeoms:
    """The robot's visual geoms by primitive type (ids looked up once from the model).
    ``rigid``: every one is welded to ``trunk`` (no joint between them: the planar robot),
    so the trunk's pose places them all."""

    def __init__(self, model: mujoco.MjModel, group: int, trunk: int | None = None) -> None:
        gid = np.flatnonzero(model.geom_group == group)
        t = model.geom_type[gid]
        self.boxes = gid[t == mujoco.mjtGeom.mjGEOM_BOX]
        self.capsules = gid[t == mujoco.mjtGeom.mjGEOM_CAPSULE]
        self.spheres = gid[t == mujoco.mjtGeom.mjGEOM_SPHERE]
        self.cylinders = gid[t == mujoco.mjtGeom.mjGEOM_CYLINDER]
        self.all = np.sort(np.concatenate([self.boxes, self.capsules, self.spheres,
                                           self.cylinders]))
        self.size = np.array(model.geom_size)
        self.trunk = trunk
        self.rigid = trunk is not None and all(
            _welded(model, int(b), trunk) for b in np.unique(model.geom_bodyid[self.all]))


def _welded(model: mujoco.MjModel, body: int, trunk: int) -> bool:
    """No joint on the chain from ``body`` up to ``trunk`` (which it descends from)."""
    while body != trunk:
        if body == 0 or model.body_jntnum[body] > 0:
            return False
        body = int(model.body_parentid[body])
    return True


def trunk_frame_poses(geoms: RobotGeoms, data: mujoco.MjData) -> dict[str, dict[str, object]]:
    """For a rigid robot, each primitive kind's poses in the trunk frame as ``from_fields``
    keywords (capsules from their start, Rerun's convention); {} otherwise."""
    if not geoms.rigid:
        return {}
    rot = data.xmat[geoms.trunk].reshape(3, 3)
    out: dict[str, dict[str, object]] = {}
    for name, g in (("boxes", geoms.boxes), ("spheres", geoms.spheres),
                    ("cylinders", geoms.cylinders), ("capsules", geoms.capsules)):
        if not len(g):
            continue
        pos = (data.geom_xpos[g] - data.xpos[geoms.trunk]) @ rot  # R^T (p - p_trunk)
        local = np.einsum("ji,njk->nik", rot, data.geom_xmat[g].reshape(-1, 3, 3))
        quat = quat_xyzw(local.reshape(-1, 9))
        if name == "capsules":  # MuJoCo's capsules are centred, Rerun's start at the origin
            out[name] = {"translations": pos - local[..., 2] * geoms.size[g, 1:2],
                         "quaternions": quat}
        elif name == "spheres":
            out[name] = {"centers": pos}
        else:
            out[name] = {"centers": pos, "quaternions": quat}
    return out


def sim_time_column(seconds: Sequence[float]) -> rr.TimeColumn:
    """The ``sim_time`` index of buffered rows: the nanoseconds ``set_time(duration=s)``
    gives each (``round(1e9 * s)``, half to even as ``np.rint``), converted in one numpy call
    (the SDK converts a list element by element)."""
    ns = np.rint(np.asarray(seconds, dtype=np.float64) * 1e9).astype(np.int64)
    return rr.TimeColumn("sim_time", duration=ns.astype("timedelta64[ns]"))


MAX_STRIP_POINTS = 1000
"""Points kept in the path / trajectory strips (thinned evenly beyond this)."""


def thin(points: np.ndarray, most: int = MAX_STRIP_POINTS) -> np.ndarray:
    """At most ``most`` points of a polyline (even stride, last point kept): the strips are
    re-logged every decision, so their size must stay bounded."""
    if len(points) <= most:
        return points
    # More points than kept: the stride exceeds 1, so the floors are distinct and the last
    # is len - 1 (what a unique over them with the last index appended gives).
    return points[np.linspace(0, len(points) - 1, most).astype(np.int64)]


class Trail:
    """A growing polyline of 3-D points in one buffer (doubling), read as an (n, 3) view."""

    def __init__(self) -> None:
        self._buf = np.zeros((256, 3))
        self._n = 0

    def __len__(self) -> int:
        return self._n

    def append(self, xyz: Sequence[float]) -> None:
        if self._n == len(self._buf):
            self._buf = np.concatenate([self._buf, np.zeros_like(self._buf)])
        self._buf[self._n] = xyz
        self._n += 1

    def array(self) -> np.ndarray:
        return self._buf[: self._n]


class ScalarColumns:
    """Scalars samples buffered per entity at their (sim_time, decision), sent as columns:
    one ``send_columns`` per entity per flush instead of one ``log`` per sample."""

    def __init__(self) -> None:
        self.rows: dict[str, list[tuple[float, int, float]]] = {}

    def add(self, entity: str, sim_time_s: float, decision: int, value: float) -> None:
        self.rows.setdefault(entity, []).append((sim_time_s, decision, value))

    def send(self, stream: rr.RecordingStream) -> None:
        for entity, rows in self.rows.items():
            t, d, v = zip(*rows, strict=True)
            stream.send_columns(entity, indexes=[sim_time_column(t),
                                                 rr.TimeColumn("decision", sequence=d)],
                                columns=rr.Scalars.columns(scalars=np.asarray(v)))
        self.rows = {}


FLUSH_DECISIONS = 50
"""The recorder sends its buffered columns (poses, overlays, metrics) every this many
decisions, at least every ``FLUSH_WALL_S`` of wall time, and on close (10 decisions cost a
planar run ~10 % more CPU: each ``send_columns`` has a fixed cost, docs/BENCHMARKS.md)."""
FLUSH_WALL_S = 1.0
"""Most wall time between two sends: a live viewer (``--spawn``) lags at most this much."""


class FlushClock:
    """When the recorder's buffers are due: every FLUSH_DECISIONS decisions or FLUSH_WALL_S."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self._at = time.monotonic() + FLUSH_WALL_S

    def due(self, decision: int) -> bool:
        return decision % FLUSH_DECISIONS == 0 or time.monotonic() >= self._at


def quat_xyzw(mat9: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions (x, y, z, w) of (n, 9) row-major rotation matrices: bit for bit
    ``mju_mat2Quat``'s branches in numpy; a row whose norm is off 1 (renormalised there) is
    left to ``mju_mat2Quat`` itself."""
    m = np.asarray(mat9, dtype=float).reshape(-1, 9)
    q = np.empty((len(m), 4))  # w, x, y, z
    m0, m1, m2, m3, m4, m5, m6, m7, m8 = m.T
    a = m0 + m4 + m8 > 0
    b = ~a & (m0 > m4) & (m0 > m8)
    c = ~a & ~b & (m4 > m8)
    e = ~a & ~b & ~c
    with np.errstate(divide="ignore", invalid="ignore"):
        for rows, big, s0, s1, s2, rest in (
                (a, 0, 1, 1, 1, ((1, m7, m5, -1), (2, m2, m6, -1), (3, m3, m1, -1))),
                (b, 1, 1, -1, -1, ((0, m7, m5, -1), (2, m1, m3, 1), (3, m2, m6, 1))),
                (c, 2, -1, 1, -1, ((0, m2, m6, -1), (1, m1, m3, 1), (3, m5, m7, 1))),
                (e, 3, -1, -1, 1, ((0, m3, m1, -1), (1, m2, m6, 1), (2, m5, m7, 1)))):
            v = 0.5 * np.sqrt(1 + s0 * m0[rows] + s1 * m4[rows] + s2 * m8[rows])  # +-x exact
            q[rows, big] = v
            for k, u, w, sign in rest:
                q[rows, k] = 0.25 * (u[rows] + sign * w[rows]) / v
    norm = np.sqrt(q[:, 0] * q[:, 0] + q[:, 1] * q[:, 1] + q[:, 2] * q[:, 2] + q[:, 3] * q[:, 3])
    t = np.zeros(4)
    for k in np.flatnonzero((np.abs(norm - 1) > mujoco.mjMINVAL) | (norm < mujoco.mjMINVAL)):
        mujoco.mju_mat2Quat(t, m[k])
        q[k] = t
    return q[:, [1, 2, 3, 0]]


def rgb(c: tuple[int, int, int]) -> np.ndarray:
    """One colour as a batch of one (the splat of a ``log`` call's ``colors=[c]``)."""
    return np.array([c], dtype=np.uint8)


class ArchetypeColumns:
    """Rows of ``stream.log(entity, arch(**fields))`` buffered at their (sim_time, decision)
    and sent per entity as one ``send_columns`` at ``send``: the same entities and values,
    a fraction of the calls. Each field of a row is a batch (an array of rows, a list of
    strips or labels); a batch of one is the splat it is in a ``log`` call."""

    def __init__(self) -> None:
        self.rows: dict[str, tuple[type, list[tuple[float, int, dict[str, object]]]]] = {}

    def add(self, entity: str, arch: type, sim_time_s: float, decision: int,
            **fields: object) -> None:
        self.rows.setdefault(entity, (arch, []))[1].append((sim_time_s, decision, fields))

    def send(self, stream: rr.RecordingStream) -> None:
        for entity, (arch, rows) in self.rows.items():
            indexes = [sim_time_column([r[0] for r in rows]),
                       rr.TimeColumn("decision", sequence=[r[1] for r in rows])]
            columns = []
            for name in rows[0][2]:
                batches = [r[2][name] for r in rows]
                lengths = [len(b) for b in batches]  # type: ignore[arg-type]
                if name == "strips" and arch is rr.LineStrips3D:  # the SDK loops per strip
                    columns.append(strips_column(batches).partition(lengths))
                    continue
                if isinstance(batches[0], np.ndarray):
                    value: object = np.concatenate(batches)
                else:
                    value = [item for b in batches for item in b]  # type: ignore[attr-defined]
                columns += [c.partition(lengths) for c in arch.columns(**{name: value})]
            stream.send_columns(entity, indexes=indexes, columns=columns)
        self.rows = {}


_STRIPS: dict[str, object] = {}


def strips_column(batches: Sequence[object]) -> rr.ComponentColumn:
    """``LineStrips3D:strips`` of buffered rows as one arrow array, built in numpy: each
    batch a (E, k, 3) array (E strips of k points: the graph's edges) or a list of (n, 3)
    strips; float32 as the SDK converts them (``tests/sim/recording/test_recording.py`` reads a
    ``log`` of each back equal). The SDK's own conversion loops over the strips in Python."""
    if not _STRIPS:
        probe = next(iter(rr.LineStrips3D.columns(strips=[np.zeros((2, 3))])))
        _STRIPS["descriptor"] = probe.descriptor
        _STRIPS["type"] = rr.components.LineStrip3DBatch([np.zeros((2, 3))]).as_arrow_array().type
    pts: list[np.ndarray] = []
    counts: list[np.ndarray] = []
    for b in batches:
        if isinstance(b, np.ndarray):
            if b.ndim != 3:
                raise ValueError(f"strips as an array must be (E, k, 3), got {b.shape}")
            pts.append(b.reshape(-1, 3))
            counts.append(np.full(b.shape[0], b.shape[1]))
        else:
            for strip in b:  # type: ignore[attr-defined]
                p = np.asarray(strip, dtype=np.float64).reshape(-1, 3)
                pts.append(p)
                counts.append(np.array([len(p)]))
    flat = (np.concatenate(pts) if pts else np.zeros((0, 3))).astype(np.float32)
    offsets = np.concatenate([[0], np.cumsum(np.concatenate(counts) if counts else [])])
    kind: pa.ListType = _STRIPS["type"]  # type: ignore[assignment]
    values = pa.FixedSizeListArray.from_arrays(pa.array(flat.ravel(), pa.float32()),
                                               type=kind.value_type)
    array = pa.ListArray.from_arrays(pa.array(offsets.astype(np.int32)), values, type=kind)
    return rr.ComponentColumn(_STRIPS["descriptor"], _ArrowBatch(array, _STRIPS["descriptor"]))


class BarChartRows:
    """``rr.BarChart`` rows of float64 values for ``ArchetypeColumns`` (``values``: a (T, n)
    array, one chart per row). The SDK converts each chart's tensor on its own (about 0.4 ms
    a ``log``) and takes no batch of tensors in ``BarChart.columns``, so the rows are built
    here as the arrow array a ``log`` of each would write (``tests/sim/recording/test_recording.py``
    reads both back equal)."""

    _type: pa.DataType | None = None
    _descriptor: object = None

    @classmethod
    def columns(cls, values: np.ndarray) -> list[rr.ComponentColumn]:
        if cls._type is None:
            probe = np.zeros(1)
            cls._type = rr.BarChart(probe).values.as_arrow_array().type
            cls._descriptor = next(iter(rr.BarChart.columns(values=probe))).descriptor
        rows = np.ascontiguousarray(values, dtype=np.float64)
        t, n = rows.shape
        union = cls._type.field("buffer").type
        children = [pa.nulls(0, pa.null())] + [
            pa.ListArray.from_arrays(pa.array(np.arange(t + 1, dtype=np.int32) * n),
                                     pa.array(rows.ravel()), type=union.field(k).type)
            if union.field(k).name == "F64" else pa.array([], type=union.field(k).type)
            for k in range(1, union.num_fields)]
        f64 = union.type_codes[[union.field(k).name for k in range(union.num_fields)].index("F64")]
        buffer = pa.UnionArray.from_buffers(union, t, [
            None, pa.py_buffer(np.full(t, f64, np.int8).tobytes()),
            pa.py_buffer(np.arange(t, dtype=np.int32).tobytes())], children=children)
        shape = pa.ListArray.from_arrays(pa.array(np.arange(t + 1, dtype=np.int32)),
                                         pa.array(np.full(t, n, np.uint64)),
                                         type=cls._type.field("shape").type)
        names = pa.nulls(t, cls._type.field("names").type)
        batch = _ArrowBatch(pa.StructArray.from_arrays([shape, names, buffer],
                                                       fields=list(cls._type)), cls._descriptor)
        return [rr.ComponentColumn(cls._descriptor, batch)]


class _ArrowBatch:
    """A component batch that is already an arrow array (``ComponentColumn``'s input)."""

    def __init__(self, array: pa.Array, descriptor: object) -> None:
        self.array, self.descriptor = array, descriptor

    def as_arrow_array(self) -> pa.Array:
        return self.array

    def component_descriptor(self) -> object:
        return self.descriptor
