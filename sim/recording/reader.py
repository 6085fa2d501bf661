"""Reading a run back from its Rerun recording alone (``trailblaze inspect``, ``validate``'s
report): the summary, the rows of any entity, from a whole file or from what a truncated one
still holds, and the body's path over the arena."""

from __future__ import annotations

import json
import os
import struct
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
from rerun.chunk import RrdReader

from trailblaze.sim.recording.blueprint import APPLICATION_ID, SUMMARY_ENTITY

_MAGIC = b"RRF2"
_FILE_HEADER = 12  # magic, version, encoding options
_MSG_HEADER = 16  # u64 kind, u64 payload length (little endian)
_END = 0  # message kind of the end of a stream (a footer and trailer follow)


class RecordingError(ValueError):
    """The file is not a readable recording of this application (one line)."""


@dataclass
class Recording:
    """The rows of the entities read from one recording, in log order.

    ``rows[entity]``: ``{column: list}`` with ``sim_time`` (seconds), ``decision`` and one
    list per component (each row's value: the component's list of instances).
    """

    path: Path
    rows: dict[str, dict[str, list[Any]]] = field(default_factory=dict)
    summary: dict[str, Any] | None = None
    truncated: str | None = None
    """None for a whole file, else what was recovered from it (one line)."""

    def column(self, entity: str, component: str) -> list[Any]:
        """One component's values per row ([] when the entity is absent)."""
        return self.rows.get(entity, {}).get(component, [])

    def times(self, entity: str) -> tuple[np.ndarray, np.ndarray]:
        """(sim_time seconds, decision) per row of an entity."""
        r = self.rows.get(entity, {})
        return (np.asarray(r.get("sim_time", []), dtype=float),
                np.asarray(r.get("decision", []), dtype=np.int64))


def read_recording(path: str | Path, entities: tuple[str, ...] = ()) -> Recording:
    """The summary and the rows of ``entities`` (exact entity paths, no leading slash).

    Raises FileNotFoundError, or RecordingError for a file that is not a Rerun recording or
    one of another application. A truncated file (an interrupted write) is read up to its
    last whole message; ``Recording.truncated`` says so.
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(str(p))
    rec = Recording(p)
    try:
        _read(p, rec, entities)
    except RecordingError:
        raise
    except Exception as err:  # OSError, ValueError and the reader's own (pyo3) error types
        cut = _whole_prefix(p)
        if cut is None:
            raise RecordingError(f"not a Rerun recording ({_first_line(err)})") from None
        size, kept, ended = cut
        if ended:  # whole messages up to the end-of-stream one: not a truncation
            raise RecordingError(f"unreadable recording ({_first_line(err)})") from None
        tmp = tempfile.NamedTemporaryFile(suffix=".rrd", delete=False)
        try:
            with open(p, "rb") as f:
                tmp.write(f.read(kept))
            tmp.close()
            rec = Recording(p, truncated=f"truncated file: read {kept} of {size} bytes "
                            "(up to its last whole message)")
            try:
                _read(Path(tmp.name), rec, entities)
            except RecordingError:
                raise
            except Exception as err2:
                raise RecordingError(f"truncated and unreadable ({_first_line(err2)})") from None
        finally:
            os.unlink(tmp.name)
        return rec
    # The reader may also stop quietly at a message cut short: no end-of-stream message.
    cut = _whole_prefix(p)
    if cut is not None and not cut[2]:
        rec.truncated = (f"truncated file: read {cut[1]} of {cut[0]} bytes (up to its last "
                         "whole message)")
    return rec


def read_summary(path: str | Path) -> dict[str, Any]:
    """The summary stored in a recording (the latest one if logged more than once).

    Raises FileNotFoundError, or ValueError (RecordingError) when the file is not a recording
    or holds no summary (e.g. the run was killed before it ended).
    """
    rec = read_recording(path)
    if rec.summary is None:
        raise RecordingError("the recording holds no summary (did the run end?)")
    return rec.summary


def _read(p: Path, rec: Recording, entities: tuple[str, ...]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "no footer/manifest": read by a whole-file scan
        reader = RrdReader(str(p))
        stores = reader.recordings()
        if not stores:
            raise RecordingError("holds no recording")
        app = stores[0].application_id
        if app != APPLICATION_ID:
            raise RecordingError(f"a recording of application {app!r}, not {APPLICATION_ID!r} "
                                 "(written by trailblaze run)")
        wanted = set(entities)
        parts: dict[str, list[pa.RecordBatch]] = {}
        for chunk in reader.stream():
            ent = chunk.entity_path.strip("/")
            if ent == SUMMARY_ENTITY:
                batch = chunk.to_record_batch()
                col = [n for n in batch.schema.names if n.endswith("TextDocument:text")]
                if col:
                    values = [v for row in batch.column(col[0]).to_pylist() if row for v in row]
                    if values:
                        rec.summary = json.loads(values[-1])
            elif ent in wanted:
                parts.setdefault(ent, []).append(chunk.to_record_batch())
    for ent, batches in parts.items():
        rec.rows[ent] = _rows(batches)


def _rows(batches: list[pa.RecordBatch]) -> dict[str, list[Any]]:
    """Rows of one entity's chunks, sorted by row id (= log order)."""
    names = sorted({n for b in batches for n in b.schema.names
                    if n not in ("log_time", "rerun.controls.RowId")})
    out: dict[str, list[Any]] = {n: [] for n in names}
    ids: list[bytes] = []
    for b in batches:
        n = b.num_rows
        ids += b.column("rerun.controls.RowId").to_pylist()
        for name in names:
            if name not in b.schema.names:
                out[name] += [None] * n
                continue
            col = b.column(name)
            if name == "sim_time":
                out[name] += (np.asarray(col.cast(pa.int64()).to_numpy(zero_copy_only=False))
                              / 1e9).tolist()
            else:
                out[name] += col.to_pylist()
    order = sorted(range(len(ids)), key=ids.__getitem__)
    return {k: [v[i] for i in order] for k, v in out.items()}


def _whole_prefix(p: Path) -> tuple[int, int, bool] | None:
    """(file size, bytes up to the end of the last whole message, whether the end-of-stream
    message was among them) of a file that starts like an .rrd; None when it does not."""
    size = p.stat().st_size
    with open(p, "rb") as f:
        data = f.read()
    if size < _FILE_HEADER + _MSG_HEADER or data[:4] != _MAGIC:
        return None
    off, ended = _FILE_HEADER, False
    while off + _MSG_HEADER <= size and not ended:
        kind, n = struct.unpack_from("<QQ", data, off)
        if off + _MSG_HEADER + n > size:
            break
        off += _MSG_HEADER + n
        ended = kind == _END
    return (size, off, ended) if off > _FILE_HEADER else None


def _first_line(err: Exception) -> str:
    return (str(err).splitlines() or [type(err).__name__])[0]


def read_path(path: str | Path) -> dict[str, Any]:
    """What a picture of the run needs, from its recording: ``trajectory`` (the body's (x, y)
    path as last logged, thinned to ``MAX_STRIP_POINTS``), ``cylinders`` ((x, y, r) rows),
    ``boxes`` and ``walls`` ((x, y, half x, half y) rows), all world metres.

    Raises ValueError when the file is not a readable recording.
    """
    last: dict[str, tuple[int, Any]] = {}
    try:
        for chunk in RrdReader(str(path)).stream():
            entity = chunk.entity_path.strip("/")
            if entity not in _PATH_ENTITIES:
                continue
            batch = chunk.to_record_batch()
            names = batch.schema.names
            at = [-1 if d is None else int(d) for d in (
                batch.column("decision").to_pylist() if "decision" in names else [None])]
            row = max(range(batch.num_rows), key=lambda k: (at[k], k))
            if entity not in last or at[row] >= last[entity][0]:  # the latest (static: -1)
                last[entity] = (at[row], {n: batch.column(n).to_pylist()[row]
                                          for n in names if ":" in n})
    except Exception as err:  # OSError, ValueError and the reader's own (pyo3) error types
        raise ValueError(f"not a readable Rerun recording: {err}") from None
    out: dict[str, Any] = {"trajectory": [], "cylinders": [], "boxes": [], "walls": []}
    if "world/robot/trajectory" in last:
        strips = last["world/robot/trajectory"][1].get("LineStrips3D:strips") or []
        out["trajectory"] = [[p[0], p[1]] for p in (strips[-1] if strips else [])]
    if "world/arena/cylinders" in last:
        row = last["world/arena/cylinders"][1]
        out["cylinders"] = [[c[0], c[1], r] for c, r in
                            zip(row["Cylinders3D:centers"], row["Cylinders3D:radii"], strict=True)]
    for key, entity in (("boxes", "world/arena/boxes"), ("walls", "world/arena/walls")):
        if entity in last:
            row = last[entity][1]
            out[key] = [[c[0], c[1], h[0], h[1]] for c, h in
                        zip(row["Boxes3D:centers"], row["Boxes3D:half_sizes"], strict=True)]
    return out


_PATH_ENTITIES = ("world/robot/trajectory", "world/arena/cylinders", "world/arena/boxes",
                  "world/arena/walls")
