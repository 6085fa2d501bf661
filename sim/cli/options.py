"""Scenario options shared by ``trailblaze run`` and ``trailblaze sweep``: the shortcuts
(``--explorer``, ``--locomotion``, ``--greedy``, ``--max-decisions``, ``--seed``) and the generic
``--set dotted.key=value``, turned into scenario field overrides whose errors name the option.

Not a command itself (``trailblaze.sim.cli.COMMANDS`` does not list it).
"""

from __future__ import annotations

import argparse
import typing
from pathlib import Path
from typing import Any

from trailblaze.contracts import Locomotion
from trailblaze.policy.explorers.names import EXPLORER_NAMES, LEARNED
from trailblaze.policy.explorers.plugin import FORMS, is_plugin_spec, resolve_spec
from trailblaze.sim.errors import InputError

# Light modules only, so that building the parser stays fast: the names' one definitions.
EXPLORER_CHOICES = EXPLORER_NAMES
LOCOMOTION_CHOICES = typing.get_args(Locomotion)
_NAMES = ", ".join(EXPLORER_CHOICES)


def add_scenario_options(p: argparse.ArgumentParser, *, seed: bool = True) -> None:
    """The scenario override options, in the order ``--help`` shows them."""
    if seed:
        p.add_argument("--seed", type=int, metavar="N", help="override the scenario's seed")
    p.add_argument("--explorer", metavar="E", help=f"{' | '.join(EXPLORER_CHOICES)} | a "
                   "checkpoint path (*.pt) | an exported policy (*.onnx) | a plugin "
                   "package.module:attr or path/to/file.py:attr (docs/PLUGINS.md)")
    p.add_argument("--locomotion", choices=LOCOMOTION_CHOICES, help="override locomotion")
    p.add_argument("--greedy", action="store_true", help="learned policies act greedily")
    p.add_argument("--max-decisions", type=int, metavar="N", help="override the decision budget")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="set_fields",
                   help="override any scenario field by its dotted path, the value read as "
                   "YAML (repeatable; applied before the options above): "
                   "--set arena.obstacles.cylinders.count=10 --set arena.size_m=[12,12]")


EXPLORER_HELP = ("a built-in name (utility, sga, frontier...), a checkpoint (*.pt), an ONNX "
                 "policy (*.onnx), or a plugin 'package.module:attr' / 'path/to/file.py:attr'")
"""The positional EXPLORER of the commands that judge one (validate, margin): every form."""


def explorer_fields(value: str) -> dict[str, Any]:
    """``--explorer E`` as scenario fields; a path must be an existing checkpoint file (a
    ``*.onnx`` export too: the registry runs it through onnxruntime), a plugin must load (its
    relative file path is taken from the current folder)."""
    if is_plugin_spec(value):
        from trailblaze.policy.explorers.plugin import PluginLoadError, load_plugin

        spec = resolve_spec(value)
        try:
            load_plugin(spec)
        except PluginLoadError as err:
            raise InputError(str(err), field="--explorer") from None
        return {"explorer.name": spec, "explorer.checkpoint": None}
    if value.endswith((".pt", ".onnx")) or "/" in value:
        if not Path(value).is_file():
            raise InputError(f"no checkpoint file {value!r}; an explorer is one of {_NAMES}, "
                             f"an existing checkpoint (*.pt, *.onnx) or a plugin {FORMS}",
                             field="--explorer")
        # The loader reads the network kind from the checkpoint's metadata.
        return {"explorer.name": "sga", "explorer.checkpoint": str(Path(value).resolve())}

    if value not in EXPLORER_NAMES:
        raise InputError(f"unknown explorer {value!r}; allowed: {_NAMES}, a checkpoint path "
                         f"(*.pt), or a plugin {FORMS}", field="--explorer")
    return {"explorer.name": value, "explorer.checkpoint": None}


def scenario_changes(args: argparse.Namespace) -> tuple[dict[str, Any], dict[str, str]]:
    """(dotted field -> value, dotted field -> the option that set it) of the command line."""
    from trailblaze.sim.scenario.loading import parse_set

    changes = parse_set(getattr(args, "set_fields", None))
    options = {k: f"--set {k}" for k in changes}
    shortcuts: list[tuple[str, dict[str, Any]]] = []
    if getattr(args, "seed", None) is not None:
        shortcuts.append(("--seed", {"seed": args.seed}))
    if args.explorer is not None:
        shortcuts.append(("--explorer", explorer_fields(args.explorer)))
    if args.locomotion is not None:
        shortcuts.append(("--locomotion", {"locomotion": args.locomotion}))
    if args.greedy:
        shortcuts.append(("--greedy", {"explorer.greedy": True}))
    if args.max_decisions is not None:
        shortcuts.append(("--max-decisions", {"limits.max_decisions": args.max_decisions}))
    for option, fields in shortcuts:
        for k, v in fields.items():
            changes.pop(k, None)  # re-inserted last: the shortcut wins over --set
            changes[k] = v
            options[k] = option
    return changes, options


def apply(scenario: Any, changes: dict[str, Any], options: dict[str, str],
          scenario_path: str | Path, file: str | None = None) -> Any:
    """The scenario with the command line's changes, validated; a checkpoint named on the
    command line must exist. Errors name the option (and ``file`` when given)."""
    from trailblaze.sim.episode.build import resolve_checkpoint
    from trailblaze.sim.scenario.loading import apply_options

    if not changes:
        return scenario
    s = apply_options(scenario, changes, options, file=file)
    option = options.get("explorer.checkpoint")
    if option and s.explorer.name in LEARNED and s.explorer.checkpoint is not None:
        ckpt = resolve_checkpoint(s, Path(scenario_path).resolve().parent)
        if not ckpt.is_file():
            raise InputError(f"checkpoint {s.explorer.checkpoint!r} does not exist", file=file,
                             field=option)
    return s
