"""Figures like the paper's Fig. sim: coverage curves with a +-1 std band, and box plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_sim(runs: dict[str, dict[str, np.ndarray]], out: Path, at_step: int = 1000) -> list[Path]:
    """Fig. sim (a)-(c) for several explorers. ``runs[name]`` has ``coverage`` (E, T) and
    ``rate`` (E,) intervention rates. Writes coverage.png, coverage_box.png,
    interventions_box.png (and fig_sim.png with all three) under ``out``."""
    plt = _plt()
    out.mkdir(parents=True, exist_ok=True)
    names = list(runs)
    paths = []

    def curve(ax):
        for name in names:
            cov = runs[name]["coverage"]
            t = np.arange(1, cov.shape[1] + 1)
            med, sd = np.median(cov, axis=0), np.std(cov, axis=0)
            ax.plot(t, med, label=name, lw=1.6)
            ax.fill_between(t, np.clip(med - sd, 0, 1), np.clip(med + sd, 0, 1), alpha=0.18)
        ax.set_xlabel("step")
        ax.set_ylabel("map coverage")
        ax.set_ylim(0, 1.02)
        ax.set_title("(a) median coverage, +-1 std")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)

    def box_cov(ax):
        at = min(at_step, min(r["coverage"].shape[1] for r in runs.values()))
        ax.boxplot([r["coverage"][:, at - 1] for r in runs.values()], tick_labels=names)
        ax.set_ylabel(f"coverage after {at} steps")
        ax.set_title(f"(b) coverage at step {at}")
        ax.grid(alpha=0.3, axis="y")
        ax.tick_params(axis="x", labelrotation=30)

    def box_rate(ax):
        ax.boxplot([runs[n]["rate"] for n in names], tick_labels=names)
        ax.set_ylabel("safety-filter interventions / decisions")
        ax.set_title("(c) intervention rate")
        ax.grid(alpha=0.3, axis="y")
        ax.tick_params(axis="x", labelrotation=30)

    for fn, fname in ((curve, "coverage.png"), (box_cov, "coverage_box.png"),
                      (box_rate, "interventions_box.png")):
        fig, ax = plt.subplots(figsize=(6, 4.2))
        fn(ax)
        fig.tight_layout()
        fig.savefig(out / fname, dpi=120)
        plt.close(fig)
        paths.append(out / fname)
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6))
    curve(axes[0])
    box_cov(axes[1])
    box_rate(axes[2])
    fig.tight_layout()
    fig.savefig(out / "fig_sim.png", dpi=110)
    plt.close(fig)
    paths.append(out / "fig_sim.png")
    return paths


def load_run(directory: Path) -> tuple[str, dict[str, np.ndarray]]:
    """(explorer name, {coverage, rate}) from an eval output directory's episodes.npz."""
    with np.load(directory / "episodes.npz") as z:
        rate = z["interventions"] / np.maximum(z["decisions"], 1)
        return label(str(z["explorer"])), {"coverage": z["coverage"], "rate": rate}


def label(explorer: str) -> str:
    """Legend name of an explorer: a checkpoint path is shown by its file stem, an exported
    policy by its file name (``sga.onnx`` beside ``sga``), a plugin file as ``stem:attr``."""
    if explorer.endswith(".onnx"):
        return Path(explorer).name
    target, sep, attr = explorer.rpartition(":")
    if sep and target.endswith(".py"):
        return f"{Path(target).stem}:{attr}"
    return Path(explorer).stem if explorer.endswith(".pt") else explorer
