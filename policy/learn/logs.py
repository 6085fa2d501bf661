"""What a training run shows and leaves behind while PPO runs: ``progress.csv`` (one row per
finished episode), SB3's log (``ppo.csv``, one row per update, and TensorBoard events in
``tb/``), a progress bar (on a terminal only), snapshots every ``save_every`` steps, the
wall-time stop, and ``training_curve.png`` at the end."""

from __future__ import annotations

import csv
import time
from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import CSVOutputFormat, KVWriter, Logger

from trailblaze.console import progress
from trailblaze.policy.model.checkpoints import save_checkpoint

COLUMNS = ("timestep", "episode_reward", "length", "coverage", "interventions", "wall_s")
"""Columns of ``progress.csv`` (rewards raw, not normalized)."""


class TensorBoardMissing(RuntimeError):
    """``tensorboard=True`` without the tensorboard package; ``str`` is one line."""


class _AppendingCSV(CSVOutputFormat):
    """SB3's CSV writer, continuing an existing file (a resumed run) instead of truncating it."""

    def __init__(self, filename: Path) -> None:
        if not filename.is_file() or filename.stat().st_size == 0:
            super().__init__(str(filename))
            return
        self.file = open(filename, "r+")  # noqa: SIM115 - SB3 closes it (Logger.close)
        self.keys = [k for k in self.file.readline().rstrip("\n").split(",") if k]
        self.file.seek(0, 2)
        self.separator = ","
        self.quotechar = '"'


def check_tensorboard() -> None:
    """``TensorBoardMissing`` unless the tensorboard package can be imported."""
    try:
        import tensorboard  # noqa: F401 - only its presence is checked here
    except ImportError:
        raise TensorBoardMissing(
            "--tensorboard needs the tensorboard package: pip install "
            "'trailblaze[tensorboard]' (or pip install tensorboard), or leave it off"
        ) from None


def sb3_logger(out: Path, tensorboard: bool, append: bool = False) -> Logger:
    """SB3's logger: ``out/ppo.csv`` (losses, KL, clip fraction, episode means, eval/*, per
    update; continued when ``append``, a resumed run) and with ``tensorboard`` the same into
    ``out/tb/``."""
    csv_path = out / "ppo.csv"
    formats: list[KVWriter] = [_AppendingCSV(csv_path) if append
                               else CSVOutputFormat(str(csv_path))]
    if tensorboard:
        check_tensorboard()
        from stable_baselines3.common.logger import TensorBoardOutputFormat

        formats.append(TensorBoardOutputFormat(str(out / "tb")))
    return Logger(folder=str(out), output_formats=formats)


class TrainingLog(BaseCallback):
    """CSV row per finished episode, live bar, snapshots, optional wall-time stop.

    Rollouts run on one torch thread, updates on the caller's count (switched here)."""

    def __init__(self, path: Path, total: int, show: bool, max_seconds: float,
                 snapshot: tuple[int, dict] | None = None, append: bool = False) -> None:
        super().__init__()
        self.append = append and path.is_file()
        self.wall_offset = _last_wall(path) if self.append else 0.0
        self.snapshot = snapshot
        self.next_snapshot = snapshot[0] if snapshot else 0
        self.path = path
        self.total = total
        self.show = show
        self.max_seconds = max_seconds
        self.rows: list[dict] = []
        self.bar = None
        self.start = time.perf_counter()
        self.update_threads = torch.get_num_threads()
        self.rollout_s = 0.0
        self._rollout_t0 = 0.0
        self.stop_requested = False  # set by the Ctrl-C handler: stop at the next env step

    def _on_rollout_start(self) -> None:
        self._rollout_t0 = time.perf_counter()
        torch.set_num_threads(1)

    def _on_rollout_end(self) -> None:
        self.rollout_s += time.perf_counter() - self._rollout_t0
        torch.set_num_threads(self.update_threads)

    def _on_training_start(self) -> None:
        mode = "a" if self.append else "w"
        self.file = open(self.path, mode, newline="")  # noqa: SIM115 - closed at training end
        self.writer = csv.DictWriter(self.file, list(COLUMNS))
        if not self.append:
            self.writer.writeheader()
        if self.snapshot:
            every = self.snapshot[0]
            self.next_snapshot = (self.model.num_timesteps // every + 1) * every
        if self.show:
            self.bar = progress(total=self.total, initial=self.model.num_timesteps, unit="step",
                                desc="train")

    def _on_step(self) -> bool:
        n = self.training_env.num_envs
        for info in self.locals["infos"]:
            ep = info.get("episode")
            if ep is None:
                continue
            row = {
                "timestep": self.num_timesteps,
                "episode_reward": round(float(ep["r"]), 3),
                "length": int(ep["l"]),
                "coverage": round(float(ep.get("coverage", info.get("coverage", 0.0))), 4),
                "interventions": int(ep.get("interventions", 0)),
                "wall_s": round(self.wall_offset + time.perf_counter() - self.start, 1),
            }
            self.rows.append(row)
            self.writer.writerow(row)
            self.file.flush()
        if self.snapshot and self.num_timesteps >= self.next_snapshot:
            every, meta = self.snapshot
            snap = dict(meta, timesteps=int(self.num_timesteps))
            save_checkpoint(self.model.policy.ac, snap,
                            self.path.parent / "snapshots" / f"step_{self.num_timesteps}.pt")
            self.next_snapshot += every
        if self.bar is not None:
            self.bar.update(n)
            if self.rows and self.n_calls % 50 == 0:
                recent = self.rows[-10:]
                self.bar.set_postfix(
                    ep_reward=f"{np.mean([r['episode_reward'] for r in recent]):.0f}",
                    coverage=f"{np.mean([r['coverage'] for r in recent]):.3f}",
                )
        if self.stop_requested:
            return False
        return not (self.max_seconds and time.perf_counter() - self.start > self.max_seconds)

    def _on_training_end(self) -> None:
        if not self.file.closed:
            self.file.close()
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _last_wall(path: Path) -> float:
    """The last ``wall_s`` of an existing ``progress.csv`` (0 without rows)."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return float(rows[-1]["wall_s"]) if rows else 0.0


def plot_curve(csv_path: Path, png_path: Path, window: int = 20) -> None:
    """Episode total reward normalized to [0, 1] with a simple moving average, vs timestep."""
    import matplotlib  # deferred: heavy, and the backend must be chosen before pyplot loads

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(csv_path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    fig, ax = plt.subplots(figsize=(6, 3.5))
    if rows:
        t = np.array([float(r["timestep"]) for r in rows])
        r = np.array([float(r["episode_reward"]) for r in rows])
        span = r.max() - r.min()
        rn = (r - r.min()) / span if span > 0 else np.zeros_like(r)
        w = max(1, min(window, len(rn) // 4))
        sma = np.convolve(rn, np.ones(w) / w, mode="valid")
        ax.plot(t, rn, color="0.8", lw=0.8, label="episode")
        ax.plot(t[w - 1 :], sma, color="C0", lw=1.8, label=f"SMA {w} episodes")
        ax.legend(loc="lower right")
    ax.set_xlabel("training steps")
    ax.set_ylabel("normalized total reward")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
