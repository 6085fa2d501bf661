"""One training run's settings (``TrainConfig``) and their checks; imports nothing heavy.

Every field has an attribute docstring: ``trailblaze train`` turns each field into one option
and its docstring into that option's help (``trailblaze.sim.cli.learning.train``). A field that
only takes some values says so in its metadata (``choices``), read by both ``validate`` and
the command line. ``validate`` raises ``ConfigError``, which names the fields involved, so
the command can name its options instead.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path

from trailblaze.policy.graph import OBSERVATIONS
from trailblaze.policy.gridworld.rewards import REWARDS, TIME_REWARD

VEC_ENVS = ("dummy", "subproc")
DEVICES = ("auto", "cpu", "cuda")


class ConfigError(ValueError):
    """A bad setting. ``template`` names the fields as ``{n_steps}`` (``{field}``: the first
    one) and values as ``{key}`` (``values``); ``render`` spells the fields, so a command can
    print its option names instead."""

    def __init__(self, template: str, *names: str, **values: object) -> None:
        self.template = template
        self.fields = names
        self.values = values
        super().__init__(self.render())

    def render(self, spell: Callable[[str], str] = str) -> str:
        """The message with each field written by ``spell`` (default: the field name)."""
        spelled = {n: spell(n) for n in self.fields}
        return self.template.format(field=spelled[self.fields[0]], **spelled, **self.values)


def skrl_batch_size(n_steps: int, n_envs: int, mini_batches: int = 64) -> int:
    """SB3 batch size equivalent to skrl's ``mini_batches`` (a count per epoch)."""
    total = n_steps * n_envs
    if mini_batches < 1 or total % mini_batches:
        raise ValueError(f"n_steps * n_envs = {total} is not divisible by {mini_batches}")
    return total // mini_batches


@dataclass(frozen=True)
class TrainConfig:
    """One training run (defaults: the paper's Table "Parameters")."""

    reward: str = field(default="sga", metadata={"choices": (*REWARDS, TIME_REWARD)})
    """Reward formulation (the paper's eight; sga is the paper's own; time: -1 per step below
    target_coverage, so the return is minus the steps to it)."""
    target_coverage: float = 0.98
    """rho*: an episode ends (and r_exp is paid) when coverage reaches it (Table: 0.98; 0.95
    with reward time trains for the steps to 95 %)."""
    observation: str = field(default="paper", metadata={"choices": OBSERVATIONS})
    """Graph observation and network: paper (the paper's, see TRAINING.md) or trailblaze (ours)."""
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
    vec_env: str = field(default="dummy", metadata={"choices": VEC_ENVS})
    """dummy (every env in this process) or subproc (one process per env)."""
    threads: int = 1
    """torch threads during PPO updates (rollouts always use one: their tensors are small);
    2 on an otherwise idle 2-core machine is ~1.3x faster."""
    imitation_steps: int = 0
    """Steps of nearest-frontier demonstrations cloned before PPO (0: none, the paper)."""
    imitation_epochs: int = 6
    """Epochs of behaviour cloning over the demonstrations."""
    critic_warmup: int = 0
    """PPO updates with the actor held still (use after imitation or init_from)."""
    init_from: str = ""
    """Start PPO from this checkpoint's actor-critic (a policy.pt of trailblaze train or of
    scripts/clone_utility.py; its observation must be this run's) instead of a fresh one
    ("": fresh); imitation_steps, if any, then clone on top of it."""
    max_frontiers: int = 256
    """Frontier nodes kept in the padded observation."""
    worlds: str = "forest"
    """The training worlds: forest (the paper's random circles), indoor (a generated floor plan
    per episode, arena kind indoor with the default building fields, on a world-rows x
    world-cols grid of 1 m cells) or a folder of map_server YAMLs (1 m cells; the episode's
    seed picks the map). Held-out and imitation worlds come from the same source."""
    world_rows: int = 20
    """Rows (y) of the indoor floor plans, cells of 1 m (indoor only)."""
    world_cols: int = 40
    """Columns (x) of the indoor floor plans, cells of 1 m (indoor only)."""
    max_minutes: float = 0.0
    """Stop PPO after this wall time and save what was learned (0: no limit)."""
    save_every: int = 0
    """Also save out/snapshots/step_N.pt every this many steps (0: only at the end)."""
    resume: bool = False
    """Continue a stopped training in out (interrupted, stopped by max_minutes, or killed)
    from its resume state (out/resume.pt, written after every PPO update: parameters,
    optimizer, step counter, reward normaliser) up to timesteps in all; the other settings
    must match the stopped run's."""
    literal_potential: bool = False
    """The SGA / SGPE potential term with the sign as printed in the paper (previous minus
    current potential); off: the reading that rewards moving toward frontiers
    (docs/EXPLORER.md, "reward sign")."""
    device: str = field(default="auto", metadata={"choices": DEVICES})
    """torch device of the networks: auto (cuda when there is one, else cpu), cpu or cuda."""
    tensorboard: bool = False
    """Also write SB3's log as TensorBoard events into out/tb/ (needs the tensorboard
    package: pip install 'trailblaze[tensorboard]')."""
    eval_every: int = 0
    """Evaluate on worlds apart from the training ones every this many steps, log it and keep
    out/best.pt (0: never)."""
    eval_episodes: int = 5
    """Evaluation worlds (episodes) per evaluation: seeds eval_seed, eval_seed + 1, ..."""
    eval_seed: int = 1_000_000
    """First seed of the evaluation worlds; must not overlap the training worlds' seeds."""
    eval_steps: int = 1000
    """Decisions per evaluation episode (it stops earlier at rho* = 0.98)."""
    eval_greedy: bool = True
    """Evaluate the most likely move (off: moves sampled from a seeded numpy Generator)."""
    progress: bool = True
    """Show a progress bar (only ever on a terminal)."""
    extra: dict = field(default_factory=dict)
    """Free-form notes copied into the metadata."""

    def validate(self) -> None:
        """``ConfigError`` naming the fields of the first bad setting."""
        for f in fields(self):
            allowed = f.metadata.get("choices")
            if allowed and getattr(self, f.name) not in allowed:
                raise ConfigError("{field} must be one of {allowed}; got {got!r}", f.name,
                                  allowed=", ".join(allowed), got=getattr(self, f.name))
        checks = [
            (("timesteps", "n_envs", "n_steps", "mini_batches", "n_epochs", "threads",
              "max_frontiers", "world_rows", "world_cols"), lambda v: v >= 1, ">= 1"),
            (("imitation_steps", "critic_warmup", "save_every", "max_minutes", "ent_coef",
              "vf_coef", "eval_every", "eval_seed"), lambda v: v >= 0, ">= 0"),
            (("eval_episodes", "eval_steps"), lambda v: v >= 1, ">= 1"),
            (("learning_rate", "clip_range", "max_grad_norm"), lambda v: v > 0, "> 0"),
            (("gamma", "gae_lambda"), lambda v: 0.0 <= v <= 1.0, "in [0, 1]"),
            (("target_coverage",), lambda v: 0.0 < v <= 1.0, "in (0, 1]"),
        ]
        for names, ok, rule in checks:
            for name in names:
                if not ok(getattr(self, name)):
                    raise ConfigError("{field} must be " + rule + "; got {got}", name,
                                      got=getattr(self, name))
        if self.worlds not in ("forest", "indoor") and not Path(self.worlds).is_dir():
            raise ConfigError("{field} must be forest, indoor or a folder of map YAMLs; got "
                              "{got!r}", "worlds", got=self.worlds)
        if self.imitation_steps and self.imitation_epochs < 1:
            raise ConfigError("{imitation_epochs} must be >= 1 when {imitation_steps} > 0",
                              "imitation_epochs", "imitation_steps")
        last_train = self.seed + self.n_envs * (self.timesteps // (self.n_steps * self.n_envs) + 2)
        if self.eval_every and (self.eval_seed < last_train
                                and self.seed < self.eval_seed + self.eval_episodes):
            raise ConfigError(
                "{eval_seed}: held-out seeds {lo}..{hi} overlap the training worlds' seeds "
                "{s0}..{last} (from {seed}); use {eval_seed} >= {last}", "eval_seed", "seed",
                lo=self.eval_seed, hi=self.eval_seed + self.eval_episodes - 1, s0=self.seed,
                last=last_train)
        total = self.n_steps * self.n_envs
        if total % self.mini_batches:
            raise ConfigError(
                "{n_steps} x {n_envs} = {total} steps per rollout is not divisible by "
                "{mini_batches} = {mb}",
                "n_steps", "n_envs", "mini_batches", total=total, mb=self.mini_batches)

    def train_seeds(self, updates_done: int) -> int:
        """Seed of the training worlds of a run (re)started after ``updates_done`` updates:
        env i gets this + i, so a resumed run explores new worlds, all below
        ``seed + n_envs * (updates + 2)``, which the held-out seeds must not reach."""
        return self.seed + self.n_envs * updates_done

    @property
    def batch_size(self) -> int:
        """SB3's mini-batch size (graphs per gradient step)."""
        return skrl_batch_size(self.n_steps, self.n_envs, self.mini_batches)
