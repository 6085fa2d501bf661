"""A recording's data as tables (``trailblaze inspect --export DIR``): ``decisions``,
``trajectory``, ``events`` as CSV (and Parquet where pyarrow is importable, which rerun-sdk
brings) and ``summary.json``, from the file alone."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from trailblaze.policy.mapping.actions import ACTIONS
from trailblaze.sim.recording.entities import DECISIONS_ENTITY, EVENTS_ENTITY, TRUNK_ENTITY
from trailblaze.sim.recording.events import Table, event_table
from trailblaze.sim.recording.reader import Recording, read_recording

ENTITIES = (DECISIONS_ENTITY, EVENTS_ENTITY, TRUNK_ENTITY, "metrics/coverage",
            "metrics/frontiers", "world/frontiers")
"""Entities the tables are made of."""
DECISION_COLUMNS = ("decision", "sim_time_s", "cell_i", "cell_j", "a_pi", "a_pi_move",
                    "a_sigma", "a_sigma_move", "intervened", "coverage", "frontiers")
"""``sim_time_s``: when the decision was taken; ``coverage`` and ``frontiers``: after its move
and the scan there (``frontiers`` empty after a fall: no scan); moves as action index and
compass name (i grows north, j east)."""
TRAJECTORY_COLUMNS = ("sim_time_s", "decision", "x", "y", "z", "yaw", "roll", "pitch")
"""The trunk at the body pose rate: world metres, radians (ZYX Euler angles)."""


def load(path: str | Path) -> Recording:
    """The recording with every entity the tables need."""
    return read_recording(path, ENTITIES)


def move_name(a: int) -> str:
    """Compass name of an action index ("stay" for the null move)."""
    di, dj = (int(v) for v in ACTIONS[a])
    name = ("N" if di > 0 else "S" if di < 0 else "") + ("E" if dj > 0 else "W" if dj < 0 else "")
    return name or "stay"


def _by_decision(rec: Recording, entity: str, values: list[float]) -> dict[int, float]:
    """Last value logged at each step of the decision timeline."""
    _, d = rec.times(entity)
    return {int(k): v for k, v in zip(d, values, strict=False)}


def decision_table(rec: Recording) -> Table:
    """One row per decision (1-based ``decision``)."""
    out: Table = {c: [] for c in DECISION_COLUMNS}
    t, _ = rec.times(DECISIONS_ENTITY)
    col = rec.column
    cov = _by_decision(rec, "metrics/coverage",
                       [v[0] for v in col("metrics/coverage", "Scalars:scalars")])
    if "metrics/frontiers" in rec.rows:
        fr = _by_decision(rec, "metrics/frontiers",
                          [v[0] for v in col("metrics/frontiers", "Scalars:scalars")])
    else:  # older recordings: count the frontier points
        fr = _by_decision(rec, "world/frontiers",
                          [len(v or []) for v in col("world/frontiers", "Points3D:positions")])
    summary_cov = (rec.summary or {}).get("coverage_at_decision", [])
    for k in range(len(t)):
        n = int(col(DECISIONS_ENTITY, "number")[k][0])
        i, j = col(DECISIONS_ENTITY, "cell")[k]
        a_pi, a_sigma = (int(col(DECISIONS_ENTITY, c)[k][0]) for c in ("a_pi", "a_sigma"))
        c = summary_cov[n - 1] if n - 1 < len(summary_cov) else cov.get(n, math.nan)
        row = {"decision": n, "sim_time_s": float(t[k]), "cell_i": int(i), "cell_j": int(j),
               "a_pi": a_pi, "a_pi_move": move_name(a_pi), "a_sigma": a_sigma,
               "a_sigma_move": move_name(a_sigma), "intervened": a_pi != a_sigma,
               "coverage": float(c), "frontiers": None if fr.get(n) is None else int(fr[n])}
        for name in DECISION_COLUMNS:
            out[name].append(row[name])
    if not t.size and summary_cov:  # older recordings: what the summary holds
        for n, c in enumerate(summary_cov, start=1):
            for name in DECISION_COLUMNS:
                out[name].append(n if name == "decision" else c if name == "coverage" else None)
    return out


def trajectory_table(rec: Recording) -> Table:
    """The trunk pose per recorded body pose sample."""
    out: Table = {c: [] for c in TRAJECTORY_COLUMNS}
    t, d = rec.times(TRUNK_ENTITY)
    if not t.size:
        return out
    pos = np.array([r[0] for r in rec.column(TRUNK_ENTITY, "Transform3D:translation")], float)
    q = np.array([r[0] for r in rec.column(TRUNK_ENTITY, "Transform3D:quaternion")], float)
    x, y, z, w = q.T
    out["sim_time_s"] = t.tolist()
    out["decision"] = d.tolist()
    out["x"], out["y"], out["z"] = (pos[:, k].tolist() for k in range(3))
    out["yaw"] = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)).tolist()
    out["roll"] = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)).tolist()
    out["pitch"] = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0)).tolist()
    return out


def write_csv(path: Path, table: Table) -> None:
    """Header row, then one row per entry (floats as Python writes them, None empty)."""
    names = list(table)
    n = len(table[names[0]]) if names else 0
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(names)
        for k in range(n):
            w.writerow(["" if table[c][k] is None else table[c][k] for c in names])


def write_parquet(path: Path, table: Table) -> bool:
    """The table as Parquet; False when pyarrow's Parquet support is not importable."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return False
    pq.write_table(pa.table({k: pa.array(v) for k, v in table.items()}), path)
    return True


def export(rec: Recording, out_dir: str | Path) -> dict[str, Any]:
    """Write the tables and the summary into ``out_dir``; returns what was written:
    {"files": [...], "rows": {table: n}, "events_from": ..., "notes": [...]}."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    events, source = event_table(rec)
    tables = {"decisions": decision_table(rec), "trajectory": trajectory_table(rec),
              "events": events}
    files, rows, notes = [], {}, []
    for name, table in tables.items():
        write_csv(out / f"{name}.csv", table)
        files.append(f"{name}.csv")
        if write_parquet(out / f"{name}.parquet", table):
            files.append(f"{name}.parquet")
        rows[name] = len(next(iter(table.values())))
    if rec.summary is not None:
        (out / "summary.json").write_text(json.dumps(rec.summary, indent=2) + "\n",
                                          encoding="utf-8")
        files.append("summary.json")
    else:
        notes.append("no summary in the recording: summary.json not written")
    if not rows["trajectory"]:
        notes.append("no trunk poses in the recording (recorded before they were logged)")
    if DECISIONS_ENTITY not in rec.rows and rows["decisions"]:
        notes.append("decisions: coverage only (recorded before the decision record)")
    if source != "recording":
        notes.append(f"events from the {source}")
    if rec.truncated:
        notes.append(rec.truncated)
    return {"files": files, "rows": rows, "events_from": source, "notes": notes}
