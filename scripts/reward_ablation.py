"""The paper's reward ablation: one PPO training per reward formulation, then Fig. sim.

Every reward is trained with the paper's observation, networks and PPO settings (only the
reward changes), ``--parallel`` trainings at a time, each on one torch thread and under the
same wall-time cap, so the comparison is at equal compute. Then each policy is evaluated on
the same worlds with ``trailblaze eval`` and Fig. sim (a)-(c) is drawn over all of them.
Resumable: a reward whose ``policy.pt`` exists is not trained again, an evaluation whose
``metrics.json`` exists is not run again.

    python -m scripts.reward_ablation --minutes 15 --episodes 100 --out runs/ablation
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from pathlib import Path

from trailblaze.policy.learn.rewards import REWARDS


def _train_cmd(reward: str, out: Path, args: argparse.Namespace) -> list[str]:
    return [
        sys.executable, "-m", "sim.cli", "train", "--reward", reward, "--observation", "paper",
        "--timesteps", str(args.timesteps), "--max-minutes", str(args.minutes),
        "--n-envs", str(args.n_envs), "--threads", "1", "--seed", str(args.seed),
        "--out", str(out), "--no-progress",
    ]


def _run_pool(cmds: list[tuple[str, list[str], Path]], parallel: int) -> None:
    pending, running = list(cmds), []
    while pending or running:
        while pending and len(running) < parallel:
            name, cmd, log = pending.pop(0)
            log.parent.mkdir(parents=True, exist_ok=True)
            fh = open(log, "w")  # noqa: SIM115 - closed when the process ends
            print(f"[ablation] start {name}: {' '.join(cmd[2:])}", flush=True)
            running.append((name, subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT), fh))
        time.sleep(2.0)
        for item in list(running):
            name, proc, fh = item
            if proc.poll() is not None:
                fh.close()
                running.remove(item)
                status = "done" if proc.returncode == 0 else f"FAILED (exit {proc.returncode})"
                print(f"[ablation] {name}: {status}", flush=True)


def main(argv: list[str] | None = None) -> int:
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
    args = p.parse_args(argv)
    rewards = [r.strip() for r in args.rewards.split(",") if r.strip()]
    bad = [r for r in rewards if r not in REWARDS]
    if bad:
        p.error(f"--rewards: unknown {', '.join(bad)}; allowed: {', '.join(REWARDS)}")

    todo = []
    for r in rewards:
        out = args.out / "train" / r
        if not (out / "policy.pt").is_file():
            todo.append((f"train {r}", _train_cmd(r, out, args), args.out / "logs" / f"{r}.log"))
    _run_pool(todo, args.parallel)

    evals = []
    for r in rewards:
        trained = args.out / "train" / r / "policy.pt"
        dest = args.out / "eval" / r
        if not trained.is_file():
            print(f"[ablation] {r}: no checkpoint, skipped", flush=True)
            continue
        # Named after the reward, so tables and legends say which is which.
        ckpt = args.out / "checkpoints" / f"{r}.pt"
        ckpt.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(trained, ckpt)
        shutil.copyfile(trained.with_suffix(".json"), ckpt.with_suffix(".json"))
        if not (dest / "metrics.json").is_file():
            evals.append((r, dest, ckpt))
    for r, dest, ckpt in evals:
        cmd = [sys.executable, "-m", "trailblaze.sim.cli", "eval", "--explorer", str(ckpt),
               "--episodes", str(args.episodes), "--steps", str(args.steps),
               "--workers", str(args.workers), "--out", str(dest), "--quiet"]
        print(f"[ablation] eval {r}", flush=True)
        subprocess.run(cmd, check=True)
    table = results_table(rewards, args.out)
    (args.out / "table.md").write_text(table + "\n")
    print(table, flush=True)
    dirs = [str(args.out / "eval" / r) for r in rewards if (args.out / "eval" / r).is_dir()]
    if dirs:
        subprocess.run([sys.executable, "-m", "trailblaze.sim.cli", "eval", "--plot", *dirs,
                        "--out", str(args.out / "fig")], check=True)
        print(f"[ablation] Fig. sim: {args.out / 'fig'}", flush=True)
    return 0


def _steps(m: dict, level: str) -> str:
    s = m["steps_to_coverage"][level]
    if s["median"] is None:
        return f"never ({s['never']})"
    return f"{s['median']:.0f}" + (f" ({s['never']} never)" if s["never"] else "")


def results_table(rewards: list[str], out: Path) -> str:
    """Markdown table: training steps reached, then the evaluation figures per reward."""
    import json

    head = ("| reward | PPO steps in the cap | steps to 80 % | to 90 % | to 95 % | coverage @250 "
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
