"""The gate's report: ``report.md`` and a self-contained ``report.html`` (inline CSS, figures
embedded as base64 PNG; the PNGs also beside it in ``figures/``), from ``validate.Report``.

Sections, in order: the verdict (which criteria failed, in which runs), the criteria, the
coverage-per-decision curves (median and IQR over seeds), collisions and falls per run, the
worst run's path over its arena, every run in a table (links to its summary and recording)
and the provenance. Figures are drawn with matplotlib's Agg backend.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

from trailblaze.sim.gate.margin import margins_html, margins_markdown
from trailblaze.sim.gate.report_failing import (
    clearance_text,
    disagreements,
    drawn,
    fail_figure_name,
    failing_html,
    failing_markdown,
    map_figure,
    reuse_lines,
    stack,
)
from trailblaze.sim.gate.suite import CRITERIA
from trailblaze.sim.gate.validate import Report, RunRecord, curve_band
from trailblaze.sim.recording.reader import read_path

FIGURES = ("coverage.png", "safety.png", "worst_run.png")
_CSS = """
body{font:15px/1.45 system-ui,-apple-system,Segoe UI,sans-serif;max-width:1180px;margin:24px auto;
padding:0 16px;color:#1d2330}h1{font-size:24px;margin:0 0 4px}h2{font-size:19px;margin:28px 0 8px;
border-bottom:1px solid #dde2ea;padding-bottom:4px}.verdict{padding:14px 18px;border-radius:8px;
font-size:20px;font-weight:600;margin:16px 0}.PASS{background:#e3f6e8;color:#13612e;
border:1px solid #9fd8b0}.FAIL{background:#fde8e8;color:#8c1d1d;border:1px solid #f0a8a8}
.INCOMPLETE{background:#fff4dc;color:#7a5200;border:1px solid #f0cf85}table{border-collapse:
collapse;font-size:13px;margin:8px 0}th,td{border:1px solid #dde2ea;padding:3px 8px;
text-align:left}th{background:#f3f5f9}td.num{text-align:right;font-variant-numeric:tabular-nums}
tr.bad td{background:#fdf0f0}img{max-width:100%;border:1px solid #eef0f4}code{font-size:12.5px;
background:#f3f5f9;padding:1px 4px;border-radius:3px}.muted{color:#667085}.wide{overflow-x:auto}
pre{background:#f6f7f9;padding:10px;overflow-x:auto;font-size:12px}h3{font-size:16px;
margin:20px 0 4px}.reason{background:#fdf0f0;border-left:4px solid #c0392b;padding:6px 10px}
"""


def write_reports(rep: Report, out_dir: str | Path) -> tuple[Path, Path]:
    """Draw the figures and write ``report.md`` and ``report.html`` into ``out_dir``."""
    out = Path(out_dir)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    worst = rep.worst()
    figs = {"coverage.png": _coverage_figure(rep, out / "figures" / "coverage.png"),
            "safety.png": _safety_figure(rep, out / "figures" / "safety.png"),
            "worst_run.png": _path_figure(rep, worst, out, out / "figures" / "worst_run.png")}
    for r in drawn(rep):
        name = fail_figure_name(r)
        figs[name] = map_figure(r, out, out / "figures" / name)
    md, page = out / "report.md", out / "report.html"
    md.write_text(_markdown(rep, worst, figs) + margins_markdown(out), encoding="utf-8")
    page.write_text(_html(rep, worst, figs, out).replace(
        "\n</body>", margins_html(out) + "\n</body>"), encoding="utf-8")
    return md, page


# ------------------------------------------------------------------------------------- data
def _fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "-"
    return f"{v:.{digits}f}" if isinstance(v, float) else str(v)


def _headline(rep: Report) -> str:
    runs = len(rep.records)
    if rep.verdict == "PASS":
        return f"PASS: every criterion holds in all {runs} runs; {clearance_text(rep)}"
    if rep.verdict == "INCOMPLETE":
        return (f"INCOMPLETE: {runs} of {runs + rep.not_run} runs judged (interrupted); "
                "run the same command again to resume")
    parts: dict[str, list[str]] = {}
    for f in rep.failures:
        n = len(rep.of(f.label))
        what = "median" if f.criterion == "min_median_coverage" else f"{len(f.seeds)} of {n} runs"
        parts.setdefault(f.criterion, []).append(f"{f.label} ({what})")
    cut = f" (interrupted: {rep.not_run} runs not run)" if rep.interrupted else ""
    return "FAIL: " + "; ".join(f"{c} in {', '.join(v)}" for c, v in parts.items()) + cut


def _criteria_rows(rep: Report) -> list[list[str]]:
    return [[e.label, *(_fmt(getattr(e.criteria, c), 2) for c in CRITERIA)]
            for e in rep.suite.entries]


def _run_rows(rep: Report) -> list[tuple[RunRecord, list[str]]]:
    bad = {(f.label, s) for f in rep.failures for s in f.seeds}
    rows = []
    for r in rep.records:
        rows.append((r, [r.label, str(r.seed), stack(r.summary) or r.locomotion or "-",
                         r.status, _fmt(r.coverage),
                         _fmt(r.decisions), _fmt(r.collisions), "1" if r.fell else "0",
                         _fmt(r.interventions), _fmt(r.min_clearance_m),
                         "FAIL" if (r.label, r.seed) in bad else "ok"]))
    return rows


def ended_where(summary: dict[str, Any]) -> str:
    """Where a stuck run stopped or what preceded a fall, one line ("" for other runs)."""
    st, fall = summary.get("stuck"), summary.get("fall")
    if summary.get("status") == "stuck" and isinstance(st, dict):
        x, y = st["position_m"]
        return (f"stuck in cell {st['cell']} at ({x:.2f}, {y:.2f}) m, declared at decision "
                f"{st['decision']}")
    if summary.get("status") == "fell" and isinstance(fall, dict):
        return f"fell at {fall['time_s']:.2f} s, cause {fall['cause']}: {fall['detail']}"
    return ""


def _ended_rows(rep: Report) -> list[list[str]]:
    return [[r.label, str(r.seed), w] for r in rep.records if (w := ended_where(r.summary))]


_RUN_HEAD = ["run", "seed", "locomotion", "status", "coverage", "decisions", "collisions",
             "falls", "interventions", "min_clearance_m", "gate"]


# --------------------------------------------------------------------------------- markdown
def _md_table(head: list[str], rows: list[list[str]]) -> list[str]:
    def esc(c: str) -> str:
        return c.replace("|", "\\|")
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head),
            *("| " + " | ".join(esc(c) for c in r) + " |" for r in rows)]


def _markdown(rep: Report, worst: RunRecord | None, figs: dict[str, bool]) -> str:
    m = rep.suite.model
    lines = [f"# Pre-hardware gate: `{rep.explorer}` on suite `{m.name}`", "",
             f"**{_headline(rep)}**", ""]
    if m.description:
        lines += [m.description, ""]
    lines += [*(f"_{line}._" for line in reuse_lines(rep)), ""] if reuse_lines(rep) else []
    if rep.verdict != "PASS":
        lines += [f"Of the runs judged: {clearance_text(rep)}.", ""]
    if rep.failures:
        lines += _md_table(["criterion", "run", "seeds", "detail"],
                           [[f.criterion, f.label, ", ".join(map(str, f.seeds)), f.detail]
                            for f in rep.failures]) + [""]
    lines += failing_markdown(rep, figs)
    lines += ["## Criteria", "", "Per run entry (`-`: not gated); docs/VALIDATE.md.", ""]
    lines += _md_table(["run", *CRITERIA], _criteria_rows(rep)) + [""]
    for title, name, caption in _figure_texts(rep, worst):
        lines += [f"## {title}", "", caption, ""]
        lines += [f"![{title}](figures/{name})", ""] if figs.get(name) else ["(no data)", ""]
    lines += ["## Runs", ""]
    rows = [[*cells, f"[json]({r.summary_file})" + (f" [rrd]({r.rrd_file})" if r.rrd_file
                                                     else "")]
            for r, cells in _run_rows(rep)]
    lines += _md_table([*_RUN_HEAD, "files"], rows) + [""]
    if disagreements(rep):
        lines += ["## Where the two stacks disagree", "",
                  "The same scenario and seed pass on one locomotion stack and fail on the "
                  "other: the verdict depends on the locomotion, not on the explorer.", ""]
        lines += _md_table(["scenario", "seed", "legged/mpc", "legged/raibert"],
                           disagreements(rep)) + [""]
    if _ended_rows(rep):
        lines += ["## Where runs got stuck or fell", ""]
        lines += _md_table(["run", "seed", "where"], _ended_rows(rep)) + [""]
    lines += ["## Provenance", "", "```", *_provenance_lines(rep), "```", ""]
    return "\n".join(lines)


def _figure_texts(rep: Report, worst: RunRecord | None) -> list[tuple[str, str, str]]:
    w = (f"Run `{worst.label}` seed {worst.seed} ({worst.status}, coverage "
         f"{_fmt(worst.coverage)}, {worst.collisions} collisions, {worst.decisions} decisions): "
         "the body's path read from its recording, over the arena's obstacles; magenta "
         "crosses are collision events.") if worst else "No run with a recording."
    return [("Coverage per decision", FIGURES[0], "Median over seeds, IQR band shaded; a run "
             "that ended early keeps its final coverage. Dashed: the coverage criterion."),
            ("Collisions and falls per run", FIGURES[1], "Every run is a dot; a run that fell "
             "is a red cross. Dashed: the collision criterion."),
            ("Worst run", FIGURES[2], w)]


def _provenance_lines(rep: Report) -> list[str]:
    p = rep.provenance
    ex = p["explorer"]
    runs_sha = [v for v in ex.get("runs_sha256", []) if v != ex.get("sha256")]
    out = [f"explorer: {ex['name']}" + (f"  file {ex['path']}  sha256 {ex['sha256']}"
                                        if ex.get("sha256") else
                                        "  (built-in: identified by the trailblaze version)"),
           *(f"          a judged run used an explorer file of sha256 {v}" for v in runs_sha),
           f"suite:    {p['suite']['path']}  sha256 {p['suite']['sha256']}"]
    out += [f"scenario: {k}  sha256 {v}" for k, v in p["scenarios"].items()]
    out += [f"command:  {p['command']}", f"date:     {p['date']}", f"host:     {p['host']}",
            f"backend:  {p['backend']}; wall time {rep.wall_time_s:.1f} s",
            *(f"reuse:    {line}" for line in reuse_lines(rep)),
            "versions: " + ", ".join(f"{k} {v}" for k, v in p["versions"].items()),
            "          " + ("every run's summary records these versions"
                            if p["runs_versions_match"] else
                            "some reused runs were made with other versions: see their summaries")]
    return out


# ------------------------------------------------------------------------------------- html
def _h(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _html_table(head: list[str], rows: list[list[str]], bad: list[bool] | None = None,
                raw_last: bool = False) -> str:
    cols = "".join(f"<th>{_h(c).replace('_', '_<wbr>')}</th>" for c in head)
    out = [f'<div class="wide"><table><tr>{cols}</tr>']
    for k, row in enumerate(rows):
        cls = ' class="bad"' if bad and bad[k] else ""
        cells = []
        for j, c in enumerate(row):
            text = c if raw_last and j == len(row) - 1 else _h(c)
            num = ' class="num"' if c.replace(".", "", 1).replace("-", "", 1).isdigit() else ""
            cells.append(f"<td{num}>{text}</td>")
        out.append(f"<tr{cls}>" + "".join(cells) + "</tr>")
    return "\n".join(out + ["</table></div>"])


def _html(rep: Report, worst: RunRecord | None, figs: dict[str, bool], out: Path) -> str:
    m = rep.suite.model
    body = [f"<h1>Pre-hardware gate: <code>{_h(rep.explorer)}</code> on suite "
            f"<code>{_h(m.name)}</code></h1>",
            f'<div class="verdict {rep.verdict}">{_h(_headline(rep))}</div>']
    if m.description:
        body.append(f'<p class="muted">{_h(m.description)}</p>')
    body += [f'<p class="muted"><i>{_h(line)}.</i></p>' for line in reuse_lines(rep)]
    if rep.verdict != "PASS":
        body.append(f"<p>Of the runs judged: {_h(clearance_text(rep))}.</p>")
    if rep.failures:
        body.append(_html_table(["criterion", "run", "seeds", "detail"],
                                [[f.criterion, f.label, ", ".join(map(str, f.seeds)), f.detail]
                                 for f in rep.failures]))
    body += failing_html(rep, figs, out)
    body += ["<h2>Criteria</h2>", '<p class="muted">Per run entry (-: not gated); see '
             "docs/VALIDATE.md.</p>", _html_table(["run", *CRITERIA], _criteria_rows(rep))]
    for title, name, caption in _figure_texts(rep, worst):
        body += [f"<h2>{_h(title)}</h2>", f'<p class="muted">{_h(caption)}</p>']
        if figs.get(name):
            data = base64.b64encode((out / "figures" / name).read_bytes()).decode("ascii")
            body.append(f'<img alt="{_h(title)}" src="data:image/png;base64,{data}">')
        else:
            body.append("<p>(no data)</p>")
    runs = _run_rows(rep)
    rows = [[*cells, f'<a href="{_h(r.summary_file)}">json</a>' + (
        f' <a href="{_h(r.rrd_file)}">rrd</a>' if r.rrd_file else "")] for r, cells in runs]
    body += ["<h2>Runs</h2>", _html_table([*_RUN_HEAD, "files"], rows,
                                          [c[-1] == "FAIL" for _, c in runs], raw_last=True)]
    if disagreements(rep):
        body += ["<h2>Where the two stacks disagree</h2>",
                 "<p>The same scenario and seed pass on one locomotion stack and fail on the "
                 "other: the verdict depends on the locomotion, not on the explorer.</p>",
                 _html_table(["scenario", "seed", "legged/mpc", "legged/raibert"],
                             disagreements(rep))]
    if _ended_rows(rep):
        body += ["<h2>Where runs got stuck or fell</h2>",
                 _html_table(["run", "seed", "where"], _ended_rows(rep))]
    body += ["<h2>Provenance</h2>", "<pre>" + _h("\n".join(_provenance_lines(rep))) + "</pre>"]
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{_h(rep.verdict)}: {_h(rep.explorer)} on {_h(m.name)}</title>\n"
            f"<style>{_CSS}</style>\n</head>\n<body>\n" + "\n".join(body) + "\n</body>\n</html>\n")


# ---------------------------------------------------------------------------------- figures
def _labels(rep: Report) -> list[str]:
    return [e.label for e in rep.suite.entries]


def _coverage_figure(rep: Report, path: Path) -> bool:
    import matplotlib.pyplot as plt

    labels = [lb for lb in _labels(rep) if rep.of(lb)]
    if not labels:
        return False
    cols = min(3, len(labels))
    rows = -(-len(labels) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    crit = {e.label: e.criteria for e in rep.suite.entries}
    for ax, label in zip(axes.flat, labels, strict=False):
        runs = rep.of(label)
        xs, med, lo, hi = curve_band(runs)
        ax.fill_between(xs, lo, hi, color="#7aa6e0", alpha=0.35, lw=0, label="IQR")
        ax.plot(xs, med, color="#1f4f96", lw=1.8, label=f"median of {len(runs)} seeds")
        c = crit[label].min_coverage
        if c is not None:
            ax.axhline(c, color="#c0392b", ls="--", lw=1, label=f"min_coverage {c:g}")
        ax.set(title=label, xlabel="decision", ylabel="coverage", ylim=(0, 1.02))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    for ax in list(axes.flat)[len(labels):]:
        ax.set_visible(False)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _safety_figure(rep: Report, path: Path) -> bool:
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    labels = [lb for lb in _labels(rep) if rep.of(lb)]
    if not labels:
        return False
    fig, ax = plt.subplots(figsize=(max(5.0, 1.6 * len(labels) + 2), 3.4))
    for k, label in enumerate(labels):
        runs = [r for r in rep.of(label) if r.collisions is not None]
        n = max(1, len(runs))
        for j, r in enumerate(runs):  # spread evenly, no random jitter: the figure is repeatable
            x = k + 0.6 * ((j + 0.5) / n - 0.5)
            ax.plot(x, r.collisions, "x" if r.fell else "o", ms=7 if r.fell else 5,
                    color="#c0392b" if r.fell else "#1f4f96", alpha=0.8)
    limit = {e.criteria.max_collisions_per_run for e in rep.suite.entries} - {None}
    for c in limit:
        ax.axhline(c, color="#c0392b", ls="--", lw=1)
    ticks = [f"{lb}\n{sum(r.fell for r in rep.of(lb))} of {len(rep.of(lb))} fell"
             for lb in labels]
    ax.set_xticks(range(len(labels)), ticks, fontsize=8)
    ax.set(ylabel="collision events per run", xlim=(-0.6, len(labels) - 0.4))
    ax.set_ylim(bottom=-0.3, top=max(1.0, ax.get_ylim()[1]))
    ax.yaxis.set_major_locator(MaxNLocator(integer=True, min_n_ticks=2))
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _path_figure(rep: Report, worst: RunRecord | None, out: Path, path: Path) -> bool:
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    if worst is None or worst.rrd_file is None:
        return False
    try:
        data = read_path(out / worst.rrd_file)
    except ValueError:
        return False
    arena = (worst.summary.get("scenario_effective") or {}).get("arena") or {}
    w, h = arena.get("size_m") or (10.0, 10.0)
    cell = float(arena.get("cell_size_m") or 1.0)
    fig, ax = plt.subplots(figsize=(6.4, 6.4 * h / w + 0.6) if w >= h else (6.4 * w / h, 7.0))
    ax.add_patch(Rectangle((0, 0), w, h, fc="#f4f1ea", ec="#888"))
    for x in range(int(w / cell) + 1):
        ax.plot([x * cell] * 2, [0, h], color="#ddd", lw=0.4, zorder=1)
    for y in range(int(h / cell) + 1):
        ax.plot([0, w], [y * cell] * 2, color="#ddd", lw=0.4, zorder=1)
    for x, y, r in data["cylinders"]:
        ax.add_patch(Circle((x, y), r, fc="#6b6f76", ec="none", zorder=2))
    for x, y, hx, hy in data["boxes"] + data["walls"]:
        ax.add_patch(Rectangle((x - hx, y - hy), 2 * hx, 2 * hy, fc="#6b6f76", ec="none",
                               zorder=2))
    traj = data["trajectory"]
    if traj:
        xy = list(zip(*traj, strict=True))
        ax.plot(xy[0], xy[1], color="#1f4f96", lw=1.3, zorder=3, label="body path")
    end = worst.summary.get("final_cell")
    if traj and end:  # the trail is logged before each move: the last one ends at final_cell
        ax.plot([traj[-1][0], (end[1] + 0.5) * cell], [traj[-1][1], (end[0] + 0.5) * cell],
                color="#1f4f96", lw=1.3, ls=":", zorder=3, label="last move")
    for key, mark, color in (("start_cell", "o", "#13a15a"), ("final_cell", "s", "#e67e22")):
        i, j = (worst.summary.get(key) or (None, None))[:2]
        if i is not None:
            ax.plot((j + 0.5) * cell, (i + 0.5) * cell, mark, color=color, ms=9, zorder=4,
                    label=key.replace("_", " "))
    ev = worst.summary.get("collision_events") or []
    if ev:
        ax.plot([e["position_m"][0] for e in ev], [e["position_m"][1] for e in ev], "x",
                color="#d100b4", ms=8, mew=2, zorder=5, label=f"collisions ({worst.collisions})")
    ax.set(xlim=(-0.3, w + 0.3), ylim=(-0.3, h + 0.3), aspect="equal", xlabel="x (m)",
           ylabel="y (m)", title=f"{worst.label} seed {worst.seed}: {worst.status}")
    ax.legend(fontsize=8, loc="upper right", framealpha=0.9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True

