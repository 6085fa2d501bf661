"""The gate report's failing runs: each one's end reason, reproduce command, files, map (the
robot's own map at the end with the frontiers it left and its path) and traceback; the
report's reuse and clearance lines; the locomotion stack of a run and where the two stacks
disagree. Rendered into ``report.md`` / ``report.html`` by
``trailblaze.sim.gate.report``."""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

from trailblaze.sim.gate.validate import Report, RunRecord
from trailblaze.sim.recording.reader import read_path

MAX_FAILING_FIGURES = 12
"""Failing runs drawn (map, frontiers, path; ``drawn``); the others are listed with their
reason and command."""


def _h(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "-"
    return f"{v:.{digits}f}" if isinstance(v, float) else str(v)


def clearance_text(rep: Report) -> str:
    """"smallest clearance 0.073 m (entry seed N)": the run that came closest to an obstacle."""
    near = rep.min_clearance()
    if near is None:
        return "no run came within 2 m of an obstacle"
    return (f"smallest clearance {near.min_clearance_m:.3f} m ({near.label} seed "
            f"{near.seed})")


def reuse_lines(rep: Report) -> list[str]:
    """How many stored runs were reused, why they matched, and what made the others re-run."""
    if rep.fresh:
        return ["--fresh: every run was run again, nothing stored was reused"]
    out = []
    if rep.reused:
        ex = rep.provenance["explorer"]
        who = (f"explorer file sha256 {ex['sha256'][:16]}..." if ex.get("sha256")
               else f"built-in explorer {ex['name']}")
        out.append(f"{rep.reused} runs reused from an earlier call into this folder: each "
                   "stored run's identity equals this call's (scenario sha256 and overrides, "
                   f"seed, locomotion, {who}, trailblaze "
                   f"{rep.provenance['versions'].get('trailblaze')})")
    if rep.stale:
        why = ", ".join(f"{k} differed ({n})" for k, n in rep.stale.items())
        out.append(f"{sum(rep.stale.values())} stored runs were run again: {why}")
    return out


def drawn(rep: Report) -> list[RunRecord]:
    """The failing runs that get a map: the first of each entry, then the others in order,
    ``MAX_FAILING_FIGURES`` in all."""
    failing = rep.failing()
    firsts = list({r.label: r for r in reversed(failing)}.values())[::-1]
    rest = [r for r in failing if r not in firsts]
    return (firsts + rest)[:MAX_FAILING_FIGURES]


def fail_figure_name(r: RunRecord) -> str:
    return f"fail_{r.label}_{r.seed}.png"


def failing_markdown(rep: Report, figs: dict[str, bool]) -> list[str]:
    """The report.md block of every failing run: why, how to reproduce, files, map, traceback."""
    lines: list[str] = []
    failing = rep.failing()
    if failing:
        lines += [f"## Failing runs ({len(failing)})", ""]
        for r in failing:
            lines += [f"### `{r.label}` seed {r.seed}: {r.status}", "",
                      f"Why it ended: {r.end_reason}", "",
                      "Reproduce:", "", "```", r.reproduce, "```", "",
                      f"Files: [summary]({r.summary_file})"
                      + (f", [recording]({r.rrd_file}) (`trailblaze view {r.rrd_file}`)"
                         if r.rrd_file else ", no recording"), ""]
            name = fail_figure_name(r)
            if figs.get(name):
                lines += [f"![map of {r.label} seed {r.seed}](figures/{name})", ""]
            if r.traceback:
                lines += ["Traceback:", "", "```", r.traceback.rstrip(), "```", ""]
    return lines


def failing_html(rep: Report, figs: dict[str, bool], out: Path) -> list[str]:
    """The report.html block of every failing run (the markdown block's content)."""
    body: list[str] = []
    failing = rep.failing()
    if failing:
        body.append(f"<h2>Failing runs ({len(failing)})</h2>")
        for r in failing:
            body += [f"<h3><code>{_h(r.label)}</code> seed {r.seed}: {_h(r.status)}</h3>",
                     f'<p class="reason"><b>Why it ended:</b> {_h(r.end_reason)}</p>',
                     f"<p><b>Reproduce:</b></p><pre>{_h(r.reproduce)}</pre>",
                     f'<p>Files: <a href="{_h(r.summary_file)}">summary</a>'
                     + (f', <a href="{_h(r.rrd_file)}">recording</a> (<code>trailblaze view '
                        f"{_h(r.rrd_file)}</code>)" if r.rrd_file else ", no recording")
                     + "</p>"]
            name = fail_figure_name(r)
            if figs.get(name):
                data = base64.b64encode((out / "figures" / name).read_bytes()).decode("ascii")
                body.append(f'<img alt="map of {_h(r.label)} seed {r.seed}" '
                            f'src="data:image/png;base64,{data}">')
            if r.traceback:
                body.append(f"<p><b>Traceback:</b></p><pre>{_h(r.traceback.rstrip())}</pre>")
    return body


_MAP_COLOURS = {"?": "#b9bec7", ".": "#ffffff", "#": "#3d4148", "F": "#ff8c00", "f": "#ffd08a"}


def map_figure(r: RunRecord, out: Path, path: Path) -> bool:
    """A failing run: the robot's own map at the end (``final_map``) with the frontiers it
    left, its body path from the recording, start, end and where it got stuck."""
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    rows = r.summary.get("final_map")
    if not rows:
        return False
    arena = (r.summary.get("scenario_effective") or {}).get("arena") or {}
    cell = float(arena.get("cell_size_m") or 1.0)
    keys = list(_MAP_COLOURS)
    grid = np.array([[keys.index(c) if c in keys else 0 for c in row] for row in rows])
    h, w = grid.shape[0] * cell, grid.shape[1] * cell
    fig, ax = plt.subplots(figsize=(min(9.0, 2.8 + 4.6 * w / h), 4.6))
    ax.imshow(grid, origin="lower", extent=(0, w, 0, h), interpolation="nearest",
              cmap=ListedColormap(list(_MAP_COLOURS.values())), vmin=0, vmax=len(keys) - 1)
    traj = []
    if r.rrd_file:
        try:
            traj = read_path(out / r.rrd_file)["trajectory"]
        except (ValueError, OSError):
            traj = []
    if traj:
        xy = list(zip(*traj, strict=True))
        ax.plot(xy[0], xy[1], color="#1f4f96", lw=1.5, zorder=3, label="body path")
    for key, mark, color in (("start_cell", "o", "#13a15a"), ("final_cell", "s", "#e67e22")):
        c = r.summary.get(key)
        if c:
            ax.plot((c[1] + 0.5) * cell, (c[0] + 0.5) * cell, mark, color=color, ms=9,
                    zorder=4, mec="k", label=key.replace("_", " "))
    st = r.summary.get("stuck")
    if isinstance(st, dict):
        ax.plot(*st["position_m"], "X", color="#c0392b", ms=12, mec="k", zorder=5,
                label=f"stuck ({st.get('kind')})")
    ev = r.summary.get("collision_events") or []
    if ev:
        ax.plot([e["position_m"][0] for e in ev], [e["position_m"][1] for e in ev], "x",
                color="#d100b4", ms=8, mew=2, zorder=5, label=f"collisions ({r.collisions})")
    n_f = sum(row.count("F") for row in rows)
    handles, _ = ax.get_legend_handles_labels()
    handles += [Patch(fc=_MAP_COLOURS["F"], label=f"frontier never scanned from ({n_f})"),
                Patch(fc=_MAP_COLOURS["f"], label="frontier scanned from"),
                Patch(fc=_MAP_COLOURS["?"], label="unknown"),
                Patch(fc=_MAP_COLOURS["#"], label="occupied / too close")]
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set(xlim=(0, w), ylim=(0, h), aspect="equal", xlabel="x (m)", ylabel="y (m)",
           title=f"{r.label} seed {r.seed}: {r.status}, coverage {_fmt(r.coverage)}")
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return True


def stack(summary: dict[str, Any]) -> str:
    """``legged/raibert``, ``legged/mpc`` or ``planar``: the locomotion stack of a run."""
    loc, ctrl = summary.get("locomotion"), summary.get("controller")
    if loc == "legged" and ctrl in ("raibert", "mpc"):
        return f"legged/{ctrl}"
    return str(loc) if loc else ""


def disagreements(rep: Report) -> list[list[str]]:
    """Runs of the same scenario and seed on both legged stacks where one meets every
    criterion and the other does not: the verdict depends on the locomotion, not on the
    explorer. Rows: scenario, seed, each stack's outcome."""
    bad = {(f.label, s) for f in rep.failures for s in f.seeds}
    by: dict[tuple[str, int], dict[str, tuple[bool, str]]] = {}
    for r in rep.records:
        st = stack(r.summary)
        if st.startswith("legged/"):
            fail = (r.label, r.seed) in bad
            by.setdefault((r.scenario, r.seed), {})[st] = (fail, f"{r.label}: "
                                                           f"{'FAIL' if fail else 'ok'} "
                                                           f"({r.status})")
    rows = []
    for (scen, seed), got in sorted(by.items()):
        if len(got) == 2 and len({f for f, _ in got.values()}) == 2:
            rows.append([scen, str(seed), *(got[k][1] for k in sorted(got))])
    return rows
