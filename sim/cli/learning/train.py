"""``trailblaze train``: PPO training of the GATv2 explorer in the grid world.

The options are generated from ``TrainConfig`` (``trailblaze.policy.learn.config``): one per
field, spelled ``--field-name``, typed by the field's annotation, help from its attribute
docstring, choices from its metadata; nothing is typed twice. ``ALIASES`` keeps the older
spellings (``--epochs``, ``--lr``) working. Bad settings are reported by the config in field
names (``ConfigError``) and re-spelled here as the options a user typed.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import json
import typing
from pathlib import Path

from trailblaze.policy.learn.config import ConfigError, TrainConfig
from trailblaze.sim.errors import InputError

DESCRIPTION = """Train the GATv2 exploration policy with PPO (stable-baselines3) in the grid world.

Defaults are the paper's Table "Parameters" (rollout 1024 per env, 8 epochs, 64 mini-batches
per epoch, lr 3e-4, 4e5 steps) and its graph (--observation paper); --observation trailblaze
is ours (the shipped `sga`). Writes OUT/policy.pt (plain tensors), OUT/policy.json (metadata:
reward, observation, steps, seed, git commit, wall time, throughput, every option),
OUT/progress.csv (one row per episode), OUT/ppo.csv (SB3's log, one row per update; with
--tensorboard also OUT/tb/), OUT/resume.pt (what --resume continues from) and
OUT/training_curve.png; with --eval-every OUT/eval.csv and OUT/best.pt. Load the result anywhere
an explorer is asked for: --explorer OUT/policy.pt. Every option is a TrainConfig field
(docs/TRAINING.md).
"""

EPILOG = """examples:
  trailblaze train --reward sga --out runs/train/sga-paper
  trailblaze train --reward sga --observation trailblaze --imitation-steps 20000 \\
      --critic-warmup 2 --n-steps 512 --mini-batches 8 --epochs 4 --out runs/train/sga
  trailblaze train --reward fe --timesteps 20000 --out runs/train/fe-smoke
  trailblaze train --reward sga --n-envs 16 --threads 2 --out runs/train/fast
      (16 envs: mini-batches of 256 graphs, the fastest setup here; see docs/TRAINING.md)
  trailblaze train --reward sga --eval-every 20480 --tensorboard --out runs/train/watched
      (held-out worlds every 20,480 steps, OUT/best.pt; tensorboard --logdir runs/train)
  trailblaze train --reward sga --timesteps 400000 --resume --out runs/train/watched
      (continues a stopped run from OUT/resume.pt up to 400,000 steps in all)
  trailblaze train --reward sga --literal-potential --out runs/train/sga-literal
  trailblaze train --reward sga --observation trailblaze --worlds indoor --out runs/train/indoor
      (generated floor plans of 20 x 40 cells of 1 m, as eval --worlds indoor --size 20 40)
  trailblaze train --reward sgd --gamma 0.995 --ent-coef 0.01 --no-normalize-reward \\
      --extra note=ablation --out runs/train/sgd-gamma
"""

ALIASES = {"n_epochs": ("--epochs",), "learning_rate": ("--lr",)}
"""Older spellings kept working (README, docs and scripts use them)."""
REQUIRED = ("reward", "out")
"""Fields a user must give on the command line."""
METAVARS = {int: "N", float: "X", str: "S", Path: "DIR"}


def option(name: str) -> str:
    """The option of a ``TrainConfig`` field: ``n_steps`` -> ``--n-steps``."""
    return "--" + name.replace("_", "-")


def field_docs(cls: type) -> dict[str, str]:
    """The attribute docstring of each field of a dataclass, as one line."""
    tree = ast.parse(inspect.getsource(cls))
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs = {}
    for node, nxt in zip(body, body[1:], strict=False):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)):
            docs[node.target.id] = " ".join(inspect.cleandoc(nxt.value.value).split())
    return docs


def _key_value(text: str) -> tuple[str, object]:
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except ValueError:
        return key, value


def _show(value: object) -> str:
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, int) and abs(value) >= 10_000:
        return f"{value:,}"
    return str(value)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """One option per ``TrainConfig`` field."""
    docs = field_docs(TrainConfig)
    hints = typing.get_type_hints(TrainConfig)
    defaults = TrainConfig()
    for f in dataclasses.fields(TrainConfig):
        kind = hints[f.name]
        flags = [option(f.name), *ALIASES.get(f.name, ())]
        doc = docs[f.name].replace("%", "%%")
        kw: dict[str, typing.Any] = {"dest": f.name}
        if kind is bool:
            kw.update(action=argparse.BooleanOptionalAction, default=getattr(defaults, f.name))
            doc += f" (default: {_show(kw['default'])})"
        elif kind is dict:
            kw.update(action="append", type=_key_value, metavar="KEY=VALUE", default=None)
            doc += " (repeatable; VALUE is read as JSON when it parses, else as text)"
        else:
            kw.update(type=kind, metavar=METAVARS.get(kind, "V"))
            if f.metadata.get("choices"):
                kw.update(choices=f.metadata["choices"], metavar=None)
            if f.name in REQUIRED:
                kw["required"] = True
            else:
                kw["default"] = getattr(defaults, f.name)
                doc += f" (default: {_show(kw['default'])})"
        parser.add_argument(*flags, help=doc, **kw)


def config_from_args(args: argparse.Namespace) -> TrainConfig:
    """The ``TrainConfig`` of parsed options (not yet validated)."""
    values = {f.name: getattr(args, f.name) for f in dataclasses.fields(TrainConfig)}
    values["extra"] = dict(values["extra"] or [])
    values["out"] = Path(values["out"])
    return TrainConfig(**values)


def checked_config(args: argparse.Namespace) -> TrainConfig:
    """``config_from_args``, validated; ``InputError`` naming the options otherwise."""
    cfg = config_from_args(args)
    try:
        cfg.validate()
    except ConfigError as err:
        raise InputError(err.render(option)) from None
    if cfg.out.exists() and not cfg.out.is_dir():
        raise InputError(f"{cfg.out} exists and is not a directory", field=option("out"))
    return cfg


def options_table() -> str:
    """The options as a Markdown table (docs/TRAINING.md holds it; a test keeps it in sync)."""
    docs = field_docs(TrainConfig)
    hints = typing.get_type_hints(TrainConfig)
    defaults = TrainConfig()
    rows = ["| option | default | meaning |", "|---|---|---|"]
    for f in dataclasses.fields(TrainConfig):
        flags = [option(f.name), *ALIASES.get(f.name, ())]
        default = "required" if f.name in REQUIRED else _show(getattr(defaults, f.name))
        if hints[f.name] is bool:
            flags = [f"{option(f.name)} / --no-{option(f.name)[2:]}"]
        elif hints[f.name] is dict:
            flags, default = [f"{option(f.name)} KEY=VALUE"], "none (repeatable)"
        if f.metadata.get("choices"):
            default += f" (of {', '.join(f.metadata['choices'])})"
        rows.append(f"| `{'`, `'.join(flags)}` | {default} | {docs[f.name]} |")
    return "\n".join(rows) + "\n"


def register_worlds(cfg: TrainConfig) -> None:
    """Register the world maker of ``cfg.worlds`` for ``train`` (the floor plans of
    ``world_rows`` x ``world_cols`` 1 m cells, or a folder of maps, as ``eval --worlds``
    draws them); nothing for the forest. WorldError / FileNotFoundError / a pydantic
    ValidationError for worlds that cannot be built."""
    from trailblaze.policy.learn.vec_env import WORLD_MAKERS, worlds_key
    from trailblaze.sim.world.worldsets import indoor_worlds, map_worlds

    if cfg.worlds == "forest":
        return
    if cfg.worlds == "indoor":
        make = indoor_worlds(cfg.world_rows, cfg.world_cols)
        make(0)  # a grid too small for a building fails here, not in a worker
    else:
        make, _ = map_worlds(Path(cfg.worlds))
    WORLD_MAKERS[worlds_key(cfg)] = make


def add_parser(sub, full: bool = True) -> argparse.ArgumentParser:
    """The ``train`` parser. ``full`` is the CLI's contract for costly parsers; these options
    come from a config module that imports nothing heavy, so they are always built."""
    p = sub.add_parser("train", help="PPO training of the GNN explorer", description=DESCRIPTION,
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(p)
    return p


def run(args: argparse.Namespace) -> int:
    cfg = checked_config(args)
    from pydantic import ValidationError

    from trailblaze.policy.learn.logs import TensorBoardMissing  # deferred: torch + SB3 load
    from trailblaze.policy.learn.training import train
    from trailblaze.policy.mapping.worlds import WorldError

    try:  # the same worlds as eval --worlds: floor plans by seed, or a folder of maps
        register_worlds(cfg)
    except ValidationError as err:  # the building's own check (too small a grid)
        msg = err.errors(include_url=False)[0]
        raise InputError(str(msg.get("ctx", {}).get("error", msg["msg"])),
                         field="--world-rows / --world-cols") from None
    except (WorldError, FileNotFoundError) as err:
        raise InputError(str(err), field="--worlds") from None

    try:
        path = train(cfg)
    except ConfigError as err:  # settings only the run can check: --resume, --device cuda
        raise InputError(err.render(option)) from None
    except TensorBoardMissing as err:
        raise InputError(str(err)) from None
    print(f"checkpoint: {path}")
    return 0
