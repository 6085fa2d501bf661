"""Coverage per decision of one or more physics runs, from their summary JSONs, as a PNG.

    python -m scripts.plot_run runs/nominal-sga/summary.json docs/nominal_legged_coverage.png
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv: list[str]) -> None:
    if len(argv) < 2:
        sys.exit(__doc__)
    *summaries, out = argv
    fig, ax = plt.subplots(figsize=(6, 4))
    for path in summaries:
        s = json.loads(Path(path).read_text())
        cov = s["coverage_at_decision"]
        label = (f"{Path(s['explorer']).stem} ({s['locomotion']}, seed {s['seed']}, "
                 f"{s['collisions']} collisions)")
        ax.plot(range(1, len(cov) + 1), cov, label=label)
    ax.set_xlabel("decision")
    ax.set_ylabel("map coverage")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(json.loads(Path(summaries[0]).read_text())["scenario"])
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    main(sys.argv[1:])
