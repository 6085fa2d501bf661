"""Reading a run's summary back from its Rerun recording alone (``trailblaze inspect``)."""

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
