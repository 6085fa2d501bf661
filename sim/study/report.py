"""The robustness study's report: ``DIR/study.md`` (one table per axis) and one figure per axis
(coverage, collision events, falls when the study walks legged or any run fell, and pose
error against the level; one line per explorer with its interquartile band), drawn with
matplotlib's Agg backend from ``study.json``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

PANELS = (("coverage", "final coverage"), ("collision_events", "collision events, all seeds"),
          ("pose_error_m", "pose error, run median (m)"))
"""Metric and title of each panel; ``collision_events`` is a total (no band): with a few
seeds the quartiles of a rare event are all 0."""
FALLS_PANEL = ("falls", "falls, all seeds")
"""Added before the pose error when the runs walk legged or any run fell (a total)."""
AXIS_TITLES = {"lidar": "LiDAR range noise std (m), dropout = std / 2 per m",
               "localization": "localization: noisy drift (m per square-root m walked) / "
                               "odometry"}


def _q(c: dict[str, Any], m: str, digits: int) -> str:
    q = c.get(m) or {}
    if q.get("median") is None:
        return "–"
    f = f"{{:.{digits}f}}"
    return f"{f.format(q['median'])} [{f.format(q['q1'])}, {f.format(q['q3'])}]"


def markdown(data: dict[str, Any]) -> str:
    """``study.md``: per axis, level x explorer rows, medians [q1, q3] over seeds."""
    seeds = data["seeds"]
    lines = [
        f"# Robustness study: {data['scenario']}",
        "",
        f"`{data['command']}`",
        "",
        f"{len(seeds)} seeds ({seeds[0]}-{seeds[-1]}) per condition and explorer; "
        f"{data['runs_with_results']}/{data['runs']} runs with results"
        + ("" if data["complete"] else " (INCOMPLETE: run the same command again to resume)")
        + f"; this invocation ran {data['runs_with_results'] - data['reused']} of them "
        f"({data['reused']} reused from DIR) in {data['wall_time_s']} s wall on "
        f"{data['machine']['cpus']} CPUs, load average (1, 5, 15 min) at the end "
        f"{data['machine']['load_avg_1_5_15']}.",
        "Figures are median [q1, q3] over seeds (numpy's lower method: each one a real run's); "
        "falls and collision events are totals over the seeds; pose error is each run's median.",
    ]
    header = ("| level | explorer | runs | coverage | decisions | collision events (total) "
              "| falls | pose error m | min clearance m | false free cells |")
    for axis, levels in data["axes"].items():
        lines += ["", f"## {AXIS_TITLES.get(axis, axis)}", "", header,
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for lv in levels:
            for e in data["explorers"]:
                c = data["conditions"][lv["condition"]][e]
                lines.append(
                    f"| {lv['level']} | {e} | {c['runs']} | {_q(c, 'coverage', 3)} "
                    f"| {_q(c, 'decisions', 0)} | {_q(c, 'collisions', 0)} "
                    f"({c['collision_events']}) | {c['falls']} | {_q(c, 'pose_error_m', 3)} "
                    f"| {_q(c, 'min_clearance_m', 3)} | {_q(c, 'false_free_cells', 0)} |")
    return "\n".join(lines) + "\n"


def plot_axis(data: dict[str, Any], axis: str, path: Path) -> Path:
    """One figure: a panel per ``PANELS`` metric against the axis's levels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    levels = data["axes"][axis]
    xs = list(range(len(levels)))
    chosen = list(PANELS)
    fell = any(c["falls"] for cond in data["conditions"].values() for c in cond.values())
    if fell or data.get("changes", {}).get("locomotion") == "legged":
        chosen.insert(2, FALLS_PANEL)
    fig, panels = plt.subplots(1, len(chosen), figsize=(4.2 * len(chosen), 3.4))
    for ax, (metric, title) in zip(panels, chosen, strict=True):
        for e in data["explorers"]:
            qs = [data["conditions"][lv["condition"]][e][metric] for lv in levels]
            if isinstance(qs[0], int):  # a total: a line without a band
                qs = [{"median": q, "q1": q, "q3": q} for q in qs]
            pts = [(x, q) for x, q in zip(xs, qs, strict=True) if q["median"] is not None]
            if not pts:
                continue
            x = [p[0] for p in pts]
            line, = ax.plot(x, [p[1]["median"] for p in pts], marker="o", label=e)
            ax.fill_between(x, [p[1]["q1"] for p in pts], [p[1]["q3"] for p in pts],
                            color=line.get_color(), alpha=0.15, linewidth=0)
        totals = [c[metric] for lv in levels
                  for c in data["conditions"][lv["condition"]].values()]
        if totals and all(isinstance(t, int) for t in totals):  # counts: from 0, whole
            top = max(1, *totals)
            ax.set_ylim(-0.05 * top, 1.08 * top)
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        elif metric == "pose_error_m":  # metres from 0 (all zero: ground truth, exact)
            top = max(ax.get_ylim()[1], 0.05)
            ax.set_ylim(-0.03 * top, top)
        ax.set_xticks(xs, [lv["level"] for lv in levels], fontsize=8)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    panels[0].legend(fontsize=8)
    fig.supxlabel(AXIS_TITLES.get(axis, axis), fontsize=9)
    fig.suptitle(f"{data['scenario']}: median and IQR over {len(data['seeds'])} seeds",
                 fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_report(data: dict[str, Any], out_dir: str | Path) -> list[Path]:
    """``study.md`` and ``robustness_<axis>.png`` per axis in ``out_dir``."""
    out = Path(out_dir)
    md = out / "study.md"
    md.write_text(markdown(data), encoding="utf-8")
    return [md] + [plot_axis(data, a, out / f"robustness_{a}.png") for a in data["axes"]]
