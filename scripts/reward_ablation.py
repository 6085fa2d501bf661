"""The paper's reward ablation: one PPO training per reward formulation, then Fig. sim.

Every reward is trained with the paper's observation, networks and PPO settings (only the
reward changes), ``--parallel`` trainings at a time, each on one torch thread and under the
same wall-time cap, so the comparison is at equal compute. Then each policy is evaluated on
the same worlds with ``trailblaze eval`` and Fig. sim (a)-(c) is drawn over all of them.
Each reward is evaluated as soon as its training ends (in the same slot, one process), so
the cores stay busy. Resumable: a reward whose ``policy.pt`` exists is not trained again, an
evaluation whose ``metrics.json`` exists is not run again. ``--reuse R=CHECKPOINT`` takes an
existing training of reward R (its settings must match this ablation's) instead of training
it again.

    python -m scripts.reward_ablation --minutes 15 --episodes 100 --out runs/ablation
    # the paper's full budget, the printed sign, the shipped sga-paper as the sga row:
    python -m scripts.reward_ablation --minutes 0 --literal-potential \
        --reuse sga=policy/checkpoints/sga-paper.pt --out runs/ablation-full
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

from trailblaze.policy.gridworld.rewards import REWARDS


def _train_cmd(reward: str, out: Path, args: argparse.Namespace) -> list[str]:
    return [
        sys.executable, "-m", "sim.cli", "train", "--reward", reward, "--observation", "paper",
        "--timesteps", str(args.timesteps), "--max-minutes", str(args.minutes),
        "--n-envs", str(args.n_envs), "--threads", "1", "--seed", str(args.seed),
        "--out", str(out), "--no-progress",
    ] + (["--literal-potential"] if args.literal_potential else [])


def _eval_cmd(ckpt: Path, dest: Path, args: argparse.Namespace, workers: int) -> list[str]:
    return [sys.executable, "-m", "trailblaze", "eval", "--explorer", str(ckpt),
            "--episodes", str(args.episodes), "--steps", str(args.steps),
            "--workers", str(workers), "--out", str(dest), "--quiet"]


def _reuse(spec: str, args: argparse.Namespace) -> tuple[str, Path]:
    """``R=CHECKPOINT`` -> (R, path); ValueError for a checkpoint trained otherwise than asked."""
    reward, sep, path = spec.partition("=")
    ckpt = Path(path)
    if not sep or reward not in REWARDS:
        raise ValueError(f"--reuse {spec}: expected REWARD=CHECKPOINT, REWARD one of "
                         f"{', '.join(REWARDS)}")
    meta_path = ckpt.with_suffix(".json")
    if not ckpt.is_file() or not meta_path.is_file():
        raise ValueError(f"--reuse {spec}: {ckpt} or its {meta_path.name} does not exist")
    meta = json.loads(meta_path.read_text())
    want = {"reward": reward, "observation": "paper", "seed": args.seed,
            "literal_potential": args.literal_potential}
    for key, value in want.items():
        if meta.get(key) != value:
            raise ValueError(f"--reuse {spec}: {meta_path} has {key}={meta.get(key)!r}, "
                             f"this ablation trains with {value!r}")
    if meta.get("timesteps", 0) < args.timesteps:
        raise ValueError(f"--reuse {spec}: {meta_path} has timesteps={meta.get('timesteps')}, "
                         f"fewer than --timesteps {args.timesteps}")
    return reward, ckpt


def _job(reward: str, args: argparse.Namespace, eval_workers: int) -> str:
    """Train ``reward`` unless done, then evaluate it unless done; returns a status line."""
    out = args.out / "train" / reward
    log = args.out / "logs" / f"{reward}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    if not (out / "policy.pt").is_file():
        cmd = _train_cmd(reward, out, args)
        print(f"[ablation] start {reward}: {' '.join(cmd[2:])}", flush=True)
        with open(log, "w") as fh:
            rc = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT).returncode
        if rc != 0 or not (out / "policy.pt").is_file():
            return f"{reward}: training FAILED (exit {rc}, log {log})"
    # Named after the reward, so tables and legends say which is which.
    ckpt = args.out / "checkpoints" / f"{reward}.pt"
    ckpt.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(out / "policy.pt", ckpt)
    shutil.copyfile(out / "policy.json", ckpt.with_suffix(".json"))
    dest = args.out / "eval" / reward
    if not (dest / "metrics.json").is_file():
        print(f"[ablation] eval {reward}", flush=True)
        with open(args.out / "logs" / f"{reward}.eval.log", "w") as fh:
            rc = subprocess.run(_eval_cmd(ckpt, dest, args, eval_workers), stdout=fh,
                                stderr=subprocess.STDOUT).returncode
        if rc != 0:
            return f"{reward}: evaluation FAILED (exit {rc}, log {fh.name})"
    return f"{reward}: done"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rewards", default=",".join(REWARDS),
                   help="comma-separated rewards (default: all eight)")
    p.add_argument("--minutes", type=float, default=15.0,
                   help="wall-time cap of each training (default 15)")
    p.add_argument("--timesteps", type=int, default=400_000,
                   help="step budget of each training (default 400,000, the paper's)")
    p.add_argument("--n-envs", type=int, default=4, help="environments per training (default 4)")
    p.add_argument("--parallel", type=int, default=2, help="trainings at a time (default 2)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--episodes", type=int, default=100, help="evaluation worlds (default 100)")
    p.add_argument("--steps", type=int, default=2500, help="steps per episode (default 2500)")
    p.add_argument("--workers", type=int, default=2, help="evaluation processes (default 2)")
    p.add_argument("--out", type=Path, default=Path("runs/ablation"))
    p.add_argument("--literal-potential", action="store_true",
                   help="train the potential rewards (sga, fa) with the sign as printed "
                        "(the shipped sga-paper's reading)")
    p.add_argument("--reuse", action="append", default=[], metavar="R=CHECKPOINT",
                   help="take reward R's training from CHECKPOINT (with its .json) instead "
                        "of training it; repeatable")
    return p


def main(argv: list[str] | None = None) -> int:
    p = build_parser()
    args = p.parse_args(argv)
    rewards = [r.strip() for r in args.rewards.split(",") if r.strip()]
    bad = [r for r in rewards if r not in REWARDS]
    if bad:
        p.error(f"--rewards: unknown {', '.join(bad)}; allowed: {', '.join(REWARDS)}")

    for spec in args.reuse:
        try:
            reward, ckpt = _reuse(spec, args)
        except ValueError as err:
            p.error(str(err))
        out = args.out / "train" / reward
        if not (out / "policy.pt").is_file():
            out.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(ckpt, out / "policy.pt")
            shutil.copyfile(ckpt.with_suffix(".json"), out / "policy.json")
            print(f"[ablation] {reward}: reusing {ckpt}", flush=True)

    # One slot per core: a slot trains a reward and then evaluates it, each evaluation on its
    # slot's share of --workers.
    from concurrent.futures import ThreadPoolExecutor
    eval_workers = max(1, args.workers // max(1, min(args.parallel, len(rewards))))
    with ThreadPoolExecutor(max_workers=args.parallel) as pool:
        for status in pool.map(lambda r: _job(r, args, eval_workers), rewards):
            print(f"[ablation] {status}", flush=True)
    if learning_curves(rewards, args.out, args.out / "learning_curves.png"):
        print(f"[ablation] learning curves: {args.out / 'learning_curves.png'}", flush=True)
    table = results_table(rewards, args.out)
    (args.out / "table.md").write_text(table + "\n")
    print(table, flush=True)
    dirs = [str(args.out / "eval" / r) for r in rewards if (args.out / "eval" / r).is_dir()]
    if dirs:
        subprocess.run([sys.executable, "-m", "trailblaze", "eval", "--plot", *dirs,
                        "--out", str(args.out / "fig")], check=True)
        print(f"[ablation] Fig. sim: {args.out / 'fig'}", flush=True)
    return 0


def learning_curves(rewards: list[str], out: Path, dest: Path,
                    bin_steps: int = 20_000) -> list[str]:
    """Training episodes against PPO steps, one line per reward whose training log is here (a
    ``--reuse``d reward brings only its checkpoint): (a) coverage at the episode's end, (b) its
    length (an episode ends at the coverage target or after 2,500 steps), each the mean over
    the episodes ending in each ``bin_steps`` of training. Returns the rewards drawn."""
    import csv

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, (ax_c, ax_l) = plt.subplots(1, 2, figsize=(11, 4.0))
    drawn = []
    for r in rewards:
        log = out / "train" / r / "progress.csv"
        if not log.is_file():
            continue
        with open(log) as fh:
            rows = [(int(row["timestep"]), float(row["coverage"]), int(row["length"]))
                    for row in csv.DictReader(fh)]
        if len(rows) < 2:
            continue
        steps, cov, length = np.array(rows, dtype=float).T
        idx = (steps // bin_steps).astype(int)
        bins = np.unique(idx)
        if len(bins) > 1 and (bins[-1] + 1) * bin_steps > steps[-1] + bin_steps / 2:
            bins = bins[:-1]  # the last, partial bin holds a few episodes cut by the budget
        x = (bins + 0.5) * bin_steps
        ax_c.plot(x, [cov[idx == i].mean() for i in bins], marker=".", label=r)
        ax_l.plot(x, [length[idx == i].mean() for i in bins], marker=".", label=r)
        drawn.append(r)
    ax_c.set_ylabel("coverage at the episode's end")
    ax_c.set_ylim(0, 1.02)
    ax_l.set_ylabel("episode length (steps)")
    ax_l.set_ylim(bottom=0)
    for ax, name in ((ax_c, "(a) coverage"), (ax_l, "(b) episode length")):
        ax.set_xlabel(f"PPO steps, thousands (mean per {bin_steps // 1000} k)")
        ax.xaxis.set_major_formatter(lambda v, _pos: f"{v / 1000:.0f}")
        ax.grid(alpha=0.3)
        ax.set_title(name, fontsize=10)
    ax_c.legend(loc="lower right", fontsize=8, ncol=2)
    missing = [r for r in rewards if r not in drawn]
    title = "Reward ablation: training episodes"
    if missing:
        title += f" (no training log here for {', '.join(missing)})"
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    dest.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(dest, dpi=120)
    plt.close(fig)
    return drawn


def _steps(m: dict, level: str) -> str:
    s = m["steps_to_coverage"][level]
    if s["median"] is None:
        return f"never ({s['never']})"
    return f"{s['median']:.0f}" + (f" ({s['never']} never)" if s["never"] else "")


def results_table(rewards: list[str], out: Path) -> str:
    """Markdown table: training steps reached, then the evaluation figures per reward."""
    head = ("| reward | PPO steps trained | steps to 80 % | to 90 % | to 95 % | coverage @250 "
            "| @500 | @1000 | @2500 | interventions / decision (median) |")
    lines = [head, "|" + "---|" * 10]
    for r in rewards:
        mp = out / "eval" / r / "metrics.json"
        tp = out / "train" / r / "policy.json"
        if not mp.is_file() or not tp.is_file():
            continue
        m, t = json.loads(mp.read_text()), json.loads(tp.read_text())
        cov = m["coverage_at_step"]
        lines.append(
            f"| {r} | {t['timesteps']:,} | {_steps(m, '0.8')} | {_steps(m, '0.9')} | "
            f"{_steps(m, '0.95')} | " + " | ".join(
                f"{cov[k]:.3f}" if cov.get(k) is not None else "-"
                for k in ("250", "500", "1000", "2500"))
            + f" | {m['intervention_rate']['median']:.3f} |")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
