"""The paper's Fig. rob from ``trailblaze eval`` folders: steps to 90 % coverage (median and
quartiles) per condition and explorer, the paper's own figures marked.

    python -m scripts.fig_rob runs/rob docs/fig_rob.png

ROOT holds one folder per condition (``nominal``, ``size-62``, ``size-75``, ``size-100``,
``obst-55``, ``obst-65``: docs/RESULTS.md "Robustness (Fig. rob)"), each with one
``<explorer>/metrics.json`` per explorer. Episodes that never reach 90 % are counted above
their bar.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

CONDITIONS = (("nominal", "50 x 50\n45 obst."), ("size-62", "62 x 62"),
              ("size-75", "75 x 75"), ("size-100", "100 x 100"),
              ("obst-55", "50 x 50\n55 obst."), ("obst-65", "50 x 50\n65 obst."))
PAPER_90 = {"size-75": 831, "size-100": 1405}
"""The paper's steps to 90 % (its Fig. rob, read off the figure: ~)."""


def main(argv: list[str]) -> None:
    if len(argv) != 2:
        sys.exit(__doc__)
    root, out = Path(argv[0]), Path(argv[1])
    conds = [(c, label) for c, label in CONDITIONS if (root / c).is_dir()]
    if not conds:
        sys.exit(f"{root}: no condition folders ({', '.join(c for c, _ in CONDITIONS)})")
    explorers = sorted({p.parent.name for c, _ in conds for p in (root / c).glob("*/metrics.json")})
    width = 0.8 / len(explorers)
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for k, name in enumerate(explorers):
        xs, med, lo, hi = [], [], [], []
        for i, (c, _) in enumerate(conds):
            path = root / c / name / "metrics.json"
            if not path.is_file():
                continue
            s = json.loads(path.read_text())["steps_to_coverage"]["0.9"]
            if s["median"] is None:
                continue
            x = i + (k - (len(explorers) - 1) / 2) * width
            xs.append(x)
            med.append(s["median"])
            lo.append(s["median"] - s["q1"])
            hi.append(s["q3"] - s["median"])
            if s["never"]:
                ax.annotate(f"{s['never']} never", (x, s["q3"]), textcoords="offset points",
                            xytext=(0, 3), ha="center", fontsize=6)
        ax.bar(xs, med, width, yerr=[lo, hi], capsize=2, label=name)
    marked = [(i, PAPER_90[c]) for i, (c, _) in enumerate(conds) if c in PAPER_90]
    for n, (i, v) in enumerate(marked):
        ax.plot([i - 0.45, i + 0.45], [v, v], "k--", lw=1,
                label="the paper's policy (~831, ~1,405)" if n == 0 else None)
    ax.set_xticks(range(len(conds)), [label for _, label in conds])
    ax.set_ylabel("steps to 90 % coverage (median, quartiles)")
    ax.set_title("Robustness: map size and obstacle density, 100 worlds per condition")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    main(sys.argv[1:])
