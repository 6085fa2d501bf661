"""Reading a run back from its Rerun recording alone: its summary and the body's path."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from rerun.chunk import RrdReader

from trailblaze.sim.run.blueprint import SUMMARY_ENTITY


def read_summary(path: str | Path) -> dict[str, Any]:
    """The summary stored in a recording (the latest one if logged more than once).

    Raises FileNotFoundError, or ValueError when the file is not a recording or holds no
    summary (e.g. the run was killed before it ended).
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(str(p))
    try:
        stream = RrdReader(str(p)).stream()
        text = None
        for chunk in stream:
            if chunk.entity_path.strip("/") != SUMMARY_ENTITY:
                continue
            batch = chunk.to_record_batch()
            col = [n for n in batch.schema.names if n.endswith("TextDocument:text")]
            if col:
                values = [v for row in batch.column(col[0]).to_pylist() if row for v in row]
                if values:
                    text = values[-1]
    except Exception as err:  # OSError, ValueError and the reader's own (pyo3) error types
        raise ValueError(f"not a readable Rerun recording: {err}") from None
    if text is None:
        raise ValueError("the recording holds no summary (did the run end?)")
    return json.loads(text)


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
