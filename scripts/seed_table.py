"""The Fig. sim figures of several trainings (seeds) as one table: each seed, then mean and spread.

    python -m scripts.seed_table LABEL=EVAL_DIR [LABEL=EVAL_DIR ...]

Each EVAL_DIR is a ``trailblaze eval`` output (``metrics.json``: one explorer on the same
worlds). Prints a markdown table: per seed the median steps to 80 / 90 / 95 % coverage
(with how many episodes never got there), the median coverage at steps 250 / 500 / 1,000 /
2,500 and the median intervention rate; then, per group of labels sharing a prefix before
``-s`` (``sign-s0``, ``sign-s1`` -> ``sign``), the mean and the sample standard deviation of
each figure over its seeds (the median over the seeds where a seed's median episode never
reached the level: "not reached").
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

LEVELS = ("0.8", "0.9", "0.95")
STEPS = ("250", "500", "1000", "2500")


def figures(path: Path) -> dict[str, float]:
    m = json.loads((path / "metrics.json").read_text())
    out: dict[str, float] = {}
    for lv in LEVELS:
        s = m["steps_to_coverage"][lv]
        # None: the median episode never got there (over half of them never did)
        out[f"to {lv}"] = float("inf") if s["median"] is None else float(s["median"])
        out[f"never {lv}"] = float(s["never"])
    for st in STEPS:
        out[f"@{st}"] = float(m["coverage_at_step"][st])
    out["interventions"] = float(m["intervention_rate"]["median"])
    return out


def _cell(key: str, v: float) -> str:
    if v == float("inf"):
        return "not reached"
    return f"{v:.3f}" if key.startswith("@") or key == "interventions" else f"{v:.0f}"


def row(label: str, f: dict[str, float]) -> str:
    steps = [f"{_cell('to', f[f'to {lv}'])} (never {f[f'never {lv}']:.0f})" for lv in LEVELS]
    cov = [f"{f[f'@{st}']:.3f}" for st in STEPS]
    return f"| {label} | " + " | ".join(steps + cov + [f"{f['interventions']:.3f}"]) + " |"


def spread_row(label: str, fs: list[dict[str, float]]) -> str:
    def ms(key: str) -> str:
        vals = [f[key] for f in fs]
        if any(v == float("inf") for v in vals):  # no mean: say the median over the seeds
            return f"median {_cell(key, statistics.median(vals))}"
        sd = statistics.stdev(vals) if len(vals) > 1 else 0.0
        return f"{_cell(key, statistics.mean(vals))} +- {_cell(key, sd)}"

    steps = [f"{ms(f'to {lv}')} (never {ms(f'never {lv}')})" for lv in LEVELS]
    cov = [ms(f"@{st}") for st in STEPS]
    return f"| **{label}, mean +- sd of {len(fs)}** | " + " | ".join(
        steps + cov + [ms("interventions")]) + " |"


def main(args: list[str]) -> None:
    runs = [(a.split("=", 1)[0], Path(a.split("=", 1)[1])) for a in args]
    print("| training | steps to 80 % | to 90 % | to 95 % | coverage @250 | @500 | @1000 | "
          "@2500 | interventions / decision |")
    print("|---|---|---|---|---|---|---|---|---|")
    groups: dict[str, list[dict[str, float]]] = {}
    for label, path in runs:
        f = figures(path)
        print(row(label, f))
        groups.setdefault(label.rsplit("-s", 1)[0], []).append(f)
    for g, fs in groups.items():
        print(spread_row(g, fs))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
