"""Whether two recordings hold the same rows and values in every entity (a speed change's check)."""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path
from typing import Any

from trailblaze.sim.recording.blueprint import SUMMARY_ENTITY
from trailblaze.sim.recording.reader import RrdReader, read_recording

IGNORED = ("RecordingInfo:start_time",)
"""Columns that differ between any two runs (when the recording was started)."""


def entities(path: Path) -> set[str]:
    """Every entity path of a recording (no leading slash) but the summary (its wall times
    differ from run to run; ``readback.read_summary`` reads it)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "no footer/manifest": read by a whole-file scan
        return {c.entity_path.strip("/") for c in RrdReader(str(path)).stream()} - {
            SUMMARY_ENTITY}


def _plain(v: Any) -> Any:
    if isinstance(v, float) and math.isnan(v):
        return "nan"  # NaN == NaN for the comparison
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def differences(a: Path, b: Path) -> tuple[list[str], int]:
    """(one line per differing entity or column, rows compared)."""
    ents = entities(a) | entities(b)
    ra, rb = read_recording(a, tuple(sorted(ents))), read_recording(b, tuple(sorted(ents)))
    out, rows = [], 0
    for e in sorted(ents):
        ca, cb = ra.rows.get(e), rb.rows.get(e)
        if ca is None or cb is None:
            out.append(f"{e}: only in {a if cb is None else b}")
            continue
        if set(ca) != set(cb):
            out.append(f"{e}: columns {sorted(set(ca) ^ set(cb))} in one only")
            continue
        rows += len(next(iter(ca.values()), []))
        out += [f"{e}: {c} differs ({len(ca[c])} / {len(cb[c])} rows)" for c in sorted(ca)
                if not c.endswith(IGNORED) and _plain(ca[c]) != _plain(cb[c])]
    return out, rows


def main() -> None:
    """CLI: exit 0 when two recordings are the same row for row (but for their start time),
    1 with one line per difference.

    Example: ``python sim/bench/same_recording.py before/run.rrd after/run.rrd``
    """
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    args = parser.parse_args()
    for p in (args.a, args.b):
        if not p.is_file():
            print(f"{p}: no such recording", file=sys.stderr)
            sys.exit(2)
    diff, rows = differences(args.a, args.b)
    print("\n".join(diff) if diff else f"same: {len(entities(args.a))} entities, {rows} rows")
    sys.exit(1 if diff else 0)


if __name__ == "__main__":
    main()
