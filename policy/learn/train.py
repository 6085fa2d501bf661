"""PPO training of the GATv2 explorer in the grid world: config, loop, logs, checkpoints.

``train(TrainConfig(...))`` writes into ``out``: ``policy.pt`` (plain state_dict tensors),
``policy.json`` (metadata), ``progress.csv`` (one row per finished episode) and
``training_curve.png``. ``add_arguments`` / ``main`` are the ``trailblaze train`` command.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

from trailblaze.policy.learn.env import OBSERVATIONS, GridExploreEnv, make_graph_builder
from trailblaze.policy.learn.networks import PAPER_NET, ActorCritic, NetConfig, trailblaze_net
from trailblaze.policy.learn.ppo import GraphActorCriticPolicy, GraphPPO, imitate, skrl_batch_size
from trailblaze.policy.learn.rewards import REWARDS

CHECKPOINT_FORMAT = 1


class CheckpointError(ValueError):
    """A checkpoint that is not a plain-tensor state dict of the expected shapes."""


@dataclass(frozen=True)
class TrainConfig:
    """One training run (defaults: the paper's Table "Parameters")."""

    reward: str = "sga"
    """One of the eight reward formulations."""
    observation: str = "paper"
    """``paper`` (the paper's graph and networks) or ``trailblaze`` (ours)."""
    timesteps: int = 400_000
    """Environment steps of PPO (Table: 4e5)."""
    seed: int = 0
    """Seeds the networks, PPO and the training worlds (env i gets seed + i)."""
    n_envs: int = 4
    """Parallel environments; a rollout holds n_steps * n_envs steps."""
    out: Path = Path("runs/train")
    """Output directory."""
    n_steps: int = 1024
    """Rollout length per environment (Table "Rollouts": 1024)."""
    mini_batches: int = 64
    """Mini-batches per epoch, skrl's meaning (Table: 64): batch = n_steps * n_envs / 64."""
    n_epochs: int = 8
    """Learning epochs per rollout (Table: 8)."""
    learning_rate: float = 3e-4
    """Adam learning rate (Table: 3e-4)."""
    gamma: float = 0.99
    """Discount factor (Table: 0.99)."""
    gae_lambda: float = 0.95
    """GAE lambda (skrl's default; the paper does not list it)."""
    clip_range: float = 0.2
    """PPO ratio clip epsilon (Table: 0.2)."""
    ent_coef: float = 0.0
    """Entropy bonus (skrl's default 0)."""
    vf_coef: float = 1.0
    """Value-loss scale (skrl's default 1.0; SB3's is 0.5)."""
    max_grad_norm: float = 0.5
    """Gradient-norm clip (skrl's default 0.5)."""
    normalize_reward: bool = True
    """Scale rewards by a running return std (VecNormalize); logs keep the raw rewards."""
    vec_env: str = "dummy"
    """``dummy`` (one process) or ``subproc`` (one process per env)."""
    threads: int = 1
    """torch threads during PPO updates (rollouts always use one: their tensors are small)."""
    imitation_steps: int = 0
    """Steps of nearest-frontier demonstrations cloned before PPO (0: none, the paper)."""
    imitation_epochs: int = 6
    """Epochs of behaviour cloning over the demonstrations."""
    critic_warmup: int = 0
    """PPO updates with the actor held still (use after imitation)."""
    max_frontiers: int = 256
    """Frontier nodes kept in the padded observation."""
    max_minutes: float = 0.0
    """Stop PPO after this wall time and save what was learned (0: no limit)."""
    save_every: int = 0
    """Also save ``out/snapshots/step_N.pt`` every this many steps (0: only at the end)."""
    progress: bool = True
    """Show a tqdm progress bar."""
    extra: dict = field(default_factory=dict)
    """Free-form notes copied into the metadata."""

    def validate(self) -> None:
        if self.reward not in REWARDS:
            raise ValueError(f"reward must be one of {', '.join(REWARDS)}; got {self.reward!r}")
        if self.observation not in OBSERVATIONS:
            raise ValueError(
                f"observation must be one of {', '.join(OBSERVATIONS)}; got {self.observation!r}"
            )
        if self.timesteps < 1 or self.n_envs < 1 or self.n_steps < 1:
            raise ValueError("timesteps, n_envs and n_steps must be >= 1")
        if self.vec_env not in ("dummy", "subproc"):
            raise ValueError(f"vec_env must be dummy or subproc; got {self.vec_env!r}")
        skrl_batch_size(self.n_steps, self.n_envs, self.mini_batches)


def net_config_for(cfg: TrainConfig) -> NetConfig:
    """The network of an observation kind: the paper's, or our larger one."""
    builder = make_graph_builder(_env_cfg(cfg))
    if cfg.observation == "paper":
        return PAPER_NET
    return trailblaze_net(builder.n_features, builder.edge_dim)


def _env_cfg(cfg: TrainConfig):
    from trailblaze.policy.learn.env import GridEnvConfig

    return GridEnvConfig(reward=cfg.reward, observation=cfg.observation,
                         max_frontiers=cfg.max_frontiers)


def _make_env(cfg: TrainConfig):
    env_cfg = _env_cfg(cfg)

    def make() -> Monitor:
        return Monitor(GridExploreEnv(env_cfg), info_keywords=("coverage", "interventions"))

    return make


class _Logger(BaseCallback):
    """CSV row per finished episode, tqdm bar with live figures, optional wall-time stop."""

    def __init__(self, path: Path, total: int, show: bool, max_seconds: float,
                 snapshot: tuple[int, dict] | None = None) -> None:
        super().__init__()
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

    def _on_rollout_start(self) -> None:
        self._rollout_t0 = time.perf_counter()
        torch.set_num_threads(1)

    def _on_rollout_end(self) -> None:
        self.rollout_s += time.perf_counter() - self._rollout_t0
        torch.set_num_threads(self.update_threads)

    def _on_training_start(self) -> None:
        self.file = open(self.path, "w", newline="")  # noqa: SIM115 - closed at training end
        self.writer = csv.DictWriter(
            self.file, ["timestep", "episode_reward", "length", "coverage", "interventions",
                        "wall_s"]
        )
        self.writer.writeheader()
        if self.show:
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, unit="step", dynamic_ncols=True)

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
                "wall_s": round(time.perf_counter() - self.start, 1),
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
        return not (self.max_seconds and time.perf_counter() - self.start > self.max_seconds)

    def _on_training_end(self) -> None:
        self.file.close()
        if self.bar is not None:
            self.bar.close()


def collect_demonstrations(cfg: TrainConfig, steps: int) -> tuple[dict, np.ndarray]:
    """Nearest-frontier rollouts: (padded observations, teacher moves) on seeds apart."""
    from trailblaze.policy.explorers.classical import FrontierExplorer
    from trailblaze.policy.learn.networks import move_mask

    env = GridExploreEnv(_env_cfg(cfg))
    teacher = FrontierExplorer()
    keys = list(env.observation_space.spaces)
    obs_buf: dict[str, list] = {k: [] for k in keys}
    acts: list[int] = []
    episode = 0
    obs, _ = env.reset(seed=cfg.seed + 1_000_003)
    while len(acts) < steps:
        a = teacher.act(env.view())
        ok = move_mask(torch.as_tensor(obs["action_mask"][None] > 0.5))[0, a]
        if bool(ok):
            for k in keys:
                obs_buf[k].append(obs[k])
            acts.append(a)
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            episode += 1
            obs, _ = env.reset(seed=cfg.seed + 1_000_003 + episode)
    return {k: np.stack(v) for k, v in obs_buf.items()}, np.asarray(acts, dtype=np.int64)


def train(config: TrainConfig) -> Path:
    """Train, then write checkpoint, metadata, CSV log and curve into ``config.out``."""
    config.validate()
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(config.threads)
    t0 = time.perf_counter()
    fns = [_make_env(config) for _ in range(config.n_envs)]
    venv = SubprocVecEnv(fns) if config.vec_env == "subproc" else DummyVecEnv(fns)
    venv.seed(config.seed)
    if config.normalize_reward:
        venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=config.gamma)
    net = net_config_for(config)
    model = GraphPPO(
        GraphActorCriticPolicy, venv,
        learning_rate=config.learning_rate, n_steps=config.n_steps,
        batch_size=skrl_batch_size(config.n_steps, config.n_envs, config.mini_batches),
        n_epochs=config.n_epochs, gamma=config.gamma, gae_lambda=config.gae_lambda,
        clip_range=config.clip_range, ent_coef=config.ent_coef, vf_coef=config.vf_coef,
        max_grad_norm=config.max_grad_norm, critic_warmup=config.critic_warmup,
        policy_kwargs={"net_config": net.to_dict()}, seed=config.seed, device="cpu", verbose=0,
    )
    bc_losses: list[float] = []
    if config.imitation_steps:
        obs, acts = collect_demonstrations(config, config.imitation_steps)
        rng = np.random.default_rng(config.seed)
        bc_losses = imitate(model.policy, obs, acts, config.imitation_epochs, 256, 1e-3, rng)
    t_ppo = time.perf_counter()
    snap_meta = {"format": CHECKPOINT_FORMAT, "reward": config.reward,
                 "observation": config.observation, "seed": config.seed, "net": net.to_dict(),
                 "max_frontiers": config.max_frontiers, "k": 3}
    if config.imitation_steps:
        save_checkpoint(model.policy.ac, dict(snap_meta, timesteps=0),
                        out / "snapshots" / "step_0.pt")
    logger = _Logger(out / "progress.csv", config.timesteps, config.progress,
                     config.max_minutes * 60.0,
                     (config.save_every, snap_meta) if config.save_every else None)
    model.learn(total_timesteps=config.timesteps, callback=logger)
    venv.close()
    wall = time.perf_counter() - t0
    ppo_wall = time.perf_counter() - t_ppo
    meta = {
        "format": CHECKPOINT_FORMAT,
        "reward": config.reward,
        "observation": config.observation,
        "timesteps": int(model.num_timesteps),
        "timesteps_requested": config.timesteps,
        "seed": config.seed,
        "git_commit": _git_commit(),
        "wall_time_s": round(wall, 1),
        "ppo_steps_per_s": round(model.num_timesteps / max(ppo_wall, 1e-9), 1),
        "rollout_s": round(logger.rollout_s, 3),
        "update_s": round(max(ppo_wall - logger.rollout_s, 0.0), 3),
        "threads": config.threads,
        "net": net.to_dict(),
        "max_frontiers": config.max_frontiers,
        "k": 3,
        "train": {k: (str(v) if isinstance(v, Path) else v) for k, v in asdict(config).items()},
        "imitation_losses": [round(x, 4) for x in bc_losses],
        "episodes": len(logger.rows),
    }
    save_checkpoint(model.policy.ac, meta, out / "policy.pt")
    plot_curve(out / "progress.csv", out / "training_curve.png")
    return out / "policy.pt"


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              check=True, cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def save_checkpoint(ac: ActorCritic, meta: dict, path: Path) -> None:
    """``path`` (plain tensors) and ``path.with_suffix('.json')`` (metadata)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({k: v.detach().clone().contiguous() for k, v in ac.state_dict().items()}, path)
    path.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")


def load_checkpoint(path: str | Path) -> tuple[ActorCritic, dict]:
    """The actor-critic and metadata of a checkpoint; ``CheckpointError`` if unsafe or wrong."""
    path = Path(path)
    meta_path = path.with_suffix(".json")
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    if not meta_path.is_file():
        raise CheckpointError(f"{meta_path}: metadata file missing beside the checkpoint")
    try:
        meta = json.loads(meta_path.read_text())
        net = NetConfig(**meta["net"])
    except (ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(f"{meta_path}: bad metadata ({exc})") from None
    try:
        with warnings.catch_warnings():  # the refusal below is the one message a user needs
            warnings.simplefilter("ignore")
            state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # the unpickler refuses anything but tensors and containers
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise CheckpointError(
            f"{path}: not a plain-tensor checkpoint (refused by weights_only load: {first})"
        ) from None
    if not isinstance(state, dict) or not all(
        isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in state.items()
    ):
        raise CheckpointError(f"{path}: expected a dict of named tensors")
    ac = ActorCritic(net)
    expected = ac.state_dict()
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    if missing or unexpected:
        raise CheckpointError(
            f"{path}: parameter names do not match the network (missing {missing[:3]}, "
            f"unexpected {unexpected[:3]})"
        )
    for k, v in expected.items():
        if tuple(state[k].shape) != tuple(v.shape):
            raise CheckpointError(
                f"{path}: {k} has shape {tuple(state[k].shape)}, expected {tuple(v.shape)}"
            )
    ac.load_state_dict(state)
    ac.eval()
    return ac, meta


def plot_curve(csv_path: Path, png_path: Path, window: int = 20) -> None:
    """Episode total reward normalized to [0, 1] with a simple moving average, vs timestep."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = list(csv.DictReader(open(csv_path)))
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


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``trailblaze train``."""
    d = TrainConfig()
    parser.add_argument("--reward", required=True, choices=REWARDS,
                        help="reward formulation (the paper's eight; sga is the paper's own)")
    parser.add_argument("--observation", default=d.observation, choices=OBSERVATIONS,
                        help=f"graph observation and network (default {d.observation})")
    parser.add_argument("--timesteps", type=int, default=d.timesteps,
                        help=f"PPO environment steps (default {d.timesteps:,}, the paper's)")
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--seed", type=int, default=d.seed,
                        help="seeds networks, PPO and training worlds (default 0)")
    parser.add_argument("--n-envs", type=int, default=d.n_envs,
                        help=f"parallel environments (default {d.n_envs}); a rollout is "
                             "n-steps x n-envs steps")
    parser.add_argument("--n-steps", type=int, default=d.n_steps,
                        help=f"rollout length per environment (default {d.n_steps})")
    parser.add_argument("--epochs", type=int, default=d.n_epochs,
                        help=f"PPO epochs per rollout (default {d.n_epochs})")
    parser.add_argument("--mini-batches", type=int, default=d.mini_batches,
                        help=f"mini-batches per epoch, skrl's meaning (default {d.mini_batches})")
    parser.add_argument("--vec-env", default=d.vec_env, choices=("dummy", "subproc"),
                        help="environments in this process (default) or one process each")
    parser.add_argument("--threads", type=int, default=d.threads,
                        help=f"torch threads for PPO updates (default {d.threads}; 2 on an "
                             "otherwise idle 2-core machine is ~1.3x faster)")
    parser.add_argument("--imitation-steps", type=int, default=d.imitation_steps,
                        help="nearest-frontier decisions cloned before PPO (default 0: none)")
    parser.add_argument("--critic-warmup", type=int, default=d.critic_warmup,
                        help="PPO updates with the actor frozen (use after imitation)")
    parser.add_argument("--max-minutes", type=float, default=d.max_minutes,
                        help="stop PPO after this wall time and save (default 0: no limit)")
    parser.add_argument("--lr", type=float, default=d.learning_rate,
                        help=f"Adam learning rate (default {d.learning_rate})")
    parser.add_argument("--save-every", type=int, default=d.save_every,
                        help="also save snapshots every this many steps (default 0: only at end)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def config_from_args(args: argparse.Namespace) -> TrainConfig:
    return TrainConfig(
        reward=args.reward, observation=args.observation, timesteps=args.timesteps,
        out=Path(args.out), seed=args.seed, n_envs=args.n_envs, n_steps=args.n_steps,
        n_epochs=args.epochs, mini_batches=args.mini_batches, vec_env=args.vec_env,
        threads=args.threads, imitation_steps=args.imitation_steps,
        critic_warmup=args.critic_warmup, max_minutes=args.max_minutes,
        learning_rate=args.lr, save_every=args.save_every,
        progress=not args.no_progress,
    )


def main(args: argparse.Namespace) -> int:
    """``trailblaze train``: 0 on success, 2 on bad options."""
    try:
        cfg = config_from_args(args)
        cfg.validate()
    except ValueError as exc:
        print(f"trailblaze train: {exc}")
        return 2
    path = train(cfg)
    print(f"checkpoint: {path}")
    return 0


if __name__ == "__main__":
    p = argparse.ArgumentParser(prog="python -m trailblaze.policy.learn.train")
    add_arguments(p)
    raise SystemExit(main(p.parse_args()))


__all__ = ["CheckpointError", "TrainConfig", "load_checkpoint", "main", "train"]
