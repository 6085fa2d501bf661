"""Figures of recordings (``trailblaze inspect --plot``): one run's path over the arena with its
final map and events, plus its coverage per decision; or several runs' coverage curves."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from trailblaze.sim.recording.events import Table
from trailblaze.sim.recording.reader import Recording

PLOT_ENTITIES = ("map/occupancy", "world/arena/floor", "world/arena/cylinders",
                 "world/arena/boxes")
"""Entities the run figure needs besides the tables' (``export.ENTITIES``)."""
# Map classes (recording.py's segmentation): unknown, free, occupied, frontier, agent.
_MAP_RGB = np.array([[205, 205, 205], [250, 250, 250], [40, 40, 40], [150, 205, 235],
                     [250, 250, 250]]) / 255
_EVENT_STYLE = {"collision": ("X", "#e0109c", "collision"), "fall": ("*", "#d62728", "fall"),
                "timeout": ("v", "#ff7f0e", "move timeout"), "stuck": ("s", "#9467bd", "stuck")}


def _last(rec: Recording, entity: str, component: str) -> Any:
    v = rec.column(entity, component)
    return v[-1] if v else None


def _arena(ax: Any, rec: Recording) -> tuple[float, float]:
    """The final map image, obstacles outlined; returns the arena size (m)."""
    from matplotlib.patches import Circle, Rectangle

    floor = _last(rec, "world/arena/floor", "Boxes3D:half_sizes")
    w, h = (2 * floor[0][0], 2 * floor[0][1]) if floor else (0.0, 0.0)
    buf = _last(rec, "map/occupancy", "SegmentationImage:buffer")
    fmt = _last(rec, "map/occupancy", "SegmentationImage:format")
    if buf and fmt and w > 0:
        img = np.asarray(buf[0], dtype=np.int64).reshape(fmt[0]["height"], fmt[0]["width"])
        ax.imshow(_MAP_RGB[np.clip(img, 0, 4)], extent=(0, w, 0, h), origin="upper",
                  interpolation="nearest", zorder=0)
    for centre, r in zip(_last(rec, "world/arena/cylinders", "Cylinders3D:centers") or [],
                         _last(rec, "world/arena/cylinders", "Cylinders3D:radii") or [],
                         strict=False):
        ax.add_patch(Circle(centre[:2], r, fill=False, ec="#8c734a", lw=1.5, zorder=2))
    for centre, half in zip(_last(rec, "world/arena/boxes", "Boxes3D:centers") or [],
                            _last(rec, "world/arena/boxes", "Boxes3D:half_sizes") or [],
                            strict=False):
        ax.add_patch(Rectangle((centre[0] - half[0], centre[1] - half[1]), 2 * half[0],
                               2 * half[1], fill=False, ec="#8c734a", lw=1.5, zorder=2))
    if w > 0:
        ax.add_patch(Rectangle((0, 0), w, h, fill=False, ec="#555", lw=2, zorder=2))
        ax.set_xlim(-0.2, w + 0.2)
        ax.set_ylim(-0.2, h + 0.2)
    return w, h


def _events(ax: Any, events: Table, xy_of: Any) -> None:
    """Event markers at their position (or the trunk's position at their time)."""
    for kind, (marker, colour, label) in _EVENT_STYLE.items():
        pts = [(x, y) if np.isfinite(x) else xy_of(t) for k, t, x, y in
               zip(events["kind"], events["sim_time_s"], events["x"], events["y"],
                   strict=True) if k == kind]
        if pts:
            p = np.asarray(pts, dtype=float)
            ax.scatter(p[:, 0], p[:, 1], marker=marker, s=260 if kind == "fall" else 110,
                       c=colour, ec="white", lw=0.8, zorder=9 if kind == "fall" else 8,
                       label=f"{label} ({len(p)})")


def plot_run(rec: Recording, decisions: Table, trajectory: Table, events: Table,
             out: str | Path) -> None:
    """Left: the arena, final map, trunk path, start/end, events. Right: coverage per
    decision, interventions and events marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = rec.summary or {}
    fig, (ax, ac) = plt.subplots(1, 2, figsize=(12, 5.4), width_ratios=[1.1, 1])
    _arena(ax, rec)
    tx, ty = np.asarray(trajectory["x"], float), np.asarray(trajectory["y"], float)
    tt = np.asarray(trajectory["sim_time_s"], float)
    if tx.size:
        ax.plot(tx, ty, "-", c="#3c5aa0", lw=1.8, zorder=4, label="trunk path")
        ax.scatter(tx[:1], ty[:1], marker="o", s=70, c="#2ca02c", ec="k", zorder=7,
                   label="start")
        ax.scatter(tx[-1:], ty[-1:], marker="s", s=70, c="#3c5aa0", ec="k", zorder=7,
                   label="end")

    def xy_of(t: float) -> tuple[float, float]:
        if not tx.size:
            return (np.nan, np.nan)
        k = min(int(np.searchsorted(tt, t)), tx.size - 1)
        return (tx[k], ty[k])

    _events(ax, events, xy_of)
    from matplotlib.patches import Patch

    handles = ax.get_legend_handles_labels()[0] + [
        Patch(fc=_MAP_RGB[cls], ec="#999", label=name)
        for cls, name in ((1, "known free"), (2, "known occupied"), (3, "frontier"),
                          (0, "unknown"))]
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, east)")
    ax.set_ylabel("y (m, north)")
    ax.set_title(f"{s.get('scenario', '?')} seed {s.get('seed', '?')}: "
                 f"{s.get('explorer', '?')}, {s.get('locomotion', '?')}")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0, -0.12), ncol=4, fontsize=8,
              frameon=False)

    d = np.asarray(decisions["decision"], dtype=float)
    cov = np.asarray([np.nan if c is None else c for c in decisions["coverage"]], float)
    ac.plot(d, cov, "-o", ms=3, c="#3c5aa0", label="coverage")
    iv = [n for n, flag in zip(decisions["decision"], decisions["intervened"], strict=True)
          if flag]
    for k, n in enumerate(iv):
        ac.axvline(n, c="#ff7f0e", lw=0.8, alpha=0.6, label="intervention" if k == 0 else None)
    row = 0
    for kind, (marker, colour, label) in _EVENT_STYLE.items():  # one row of marks per kind
        ds = [n for k, n in zip(events["kind"], events["decision"], strict=True)
              if k == kind and n is not None]
        if not ds:
            continue
        row += 1
        at, n = np.unique(ds, return_counts=True)
        y = np.full(len(at), 0.035 * row)
        size = (200 if kind == "fall" else 70) + 25 * np.minimum(n, 8)
        ac.scatter(at, y, marker=marker, s=size, c=colour, ec="white", zorder=5,
                   label=f"{label}s in the decision's move")
        for x_, y_, c_ in zip(at, y, n, strict=True):
            if c_ > 1:
                ac.annotate(str(c_), (x_, y_), xytext=(7, 2), textcoords="offset points",
                            fontsize=7, color=colour)
    if "target_coverage" in s:
        ac.axhline(s["target_coverage"], ls="--", c="grey", lw=1, label="target")
    from matplotlib.ticker import MaxNLocator

    ac.xaxis.set_major_locator(MaxNLocator(integer=True))
    ac.set_ylim(0, 1.02)
    ac.set_xlabel("decision")
    ac.set_ylabel("coverage (fraction of free cells known)")
    ac.set_title(f"{s.get('status', '?')}: coverage {s.get('coverage', float('nan')):.3f} after "
                 f"{s.get('decisions', len(d))} decisions")
    ac.grid(alpha=0.3)
    ac.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    plt.close(fig)


def plot_coverage(runs: list[tuple[str, Table]], out: str | Path) -> None:
    """Coverage per decision of several runs on one axis (label, decisions table)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, table in runs:
        cov = [np.nan if c is None else c for c in table["coverage"]]
        ax.plot(table["decision"], cov, "-", lw=1.8, label=label)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("decision")
    ax.set_ylabel("coverage (fraction of free cells known)")
    ax.set_title("coverage per decision")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    plt.close(fig)
