"""Runs side by side (``trailblaze inspect A.rrd B.rrd ...``): one row per figure, the best
value marked, and a warning when the runs are not of the same scenario file."""

from __future__ import annotations

import json
import math
from typing import Any

IDENTITY = ("scenario", "seed", "explorer", "locomotion", "status")
"""Rows that say what ran (no best)."""
FIGURES = (("coverage", max), ("decisions_to_target", min), ("interventions", min),
           ("collisions", min), ("move_timeouts", min), ("decisions", None),
           ("distance_m", None), ("sim_time_s", None))
"""Rows compared, with which end is better (None: neither; a run that fell early is short)."""


def decisions_to(summary: dict[str, Any], level: float) -> int | None:
    """The first decision after which coverage >= level (None: never)."""
    for k, c in enumerate(summary.get("coverage_at_decision", []), start=1):
        if c >= level:
            return k
    return None


def figures(summary: dict[str, Any]) -> dict[str, Any]:
    """The compared figures of one summary."""
    out = {k: summary.get(k) for k in IDENTITY}
    out.update({k: summary.get(k) for k, _ in FIGURES})
    out["decisions_to_target"] = decisions_to(summary, summary.get("target_coverage", 1.0))
    return out


def best(values: list[Any], better: Any) -> set[int]:
    """Indices of the best values (None never best; no best when all are equal)."""
    ok = [(k, v) for k, v in enumerate(values) if isinstance(v, int | float) and
          not (isinstance(v, float) and math.isnan(v))]
    if len(ok) < 2 or len({v for _, v in ok}) == 1:
        return set()
    top = better(v for _, v in ok)
    return {k for k, v in ok if v == top}


def notes(summaries: list[dict[str, Any]]) -> list[str]:
    """What makes the runs not directly comparable."""
    out = []
    shas = {s.get("scenario_sha256", "") for s in summaries}
    if len(shas) > 1:
        out.append("the scenarios differ (sha256 " + ", ".join(sorted(x[:12] or "?" for x in shas))
                   + "): the figures are of different worlds")
    if len({s.get("seed") for s in summaries}) > 1:
        out.append("the seeds differ: different arenas or starts")
    arenas = {json.dumps((s.get("scenario_effective") or {}).get("arena"), sort_keys=True)
              for s in summaries}
    if len(arenas) > 1:
        out.append("the arenas as run differ (scenario_effective.arena: overrides)")
    if len({s.get("target_coverage") for s in summaries}) > 1:
        out.append("the coverage targets differ")
    return out


def compare_table(labels: list[str], summaries: list[dict[str, Any]]) -> str:
    """The aligned side-by-side table (best marked ``*``), then the notes."""
    figs = [figures(s) for s in summaries]
    rows = [["", *labels]]
    for k in IDENTITY:
        rows.append([k, *(str(f[k]) for f in figs)])
    rows.append(["scenario_sha256", *(str(s.get("scenario_sha256", ""))[:12] for s in summaries)])
    for k, better in FIGURES:
        values = [f[k] for f in figs]
        top = best(values, better) if better is not None else set()
        tag = {max: " (higher better)", min: " (lower better)"}.get(better, "")
        rows.append([k + tag,
                     *(_fmt(v) + (" *" if i in top else "") for i, v in enumerate(values))])
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    text = "\n".join("  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip()
                     for r in rows)
    return "\n".join([text, *("note: " + n for n in notes(summaries))])


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    return f"{v:.4g}" if isinstance(v, float) else str(v)
