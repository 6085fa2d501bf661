"""The ``trailblaze`` command line: one subcommand per module of this package.

Exit codes (docs/DESIGN.md): 0 the job completed, 1 it ended abnormally (robot fell, physics
diverged), 2 bad input (one line naming the file / option and the allowed values).
Messages go through ``trailblaze.console`` (``-v`` more, ``-q`` fewer); data (``--json``,
tables) goes to stdout.

Subcommands of the ``trailblaze`` CLI, one module each (``add_parser`` and ``run``);
``options`` holds the scenario options that ``run`` and ``sweep`` share.

A command imports its machinery (MuJoCo, torch, Rerun) inside ``run``, not at the top: building
the parser for ``trailblaze --help`` or another command must not pay for it. Those are the only
imports of project modules inside functions besides torch-heavy ones; ``tests/test_architecture.py``
checks that none of them hides an import cycle.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

# Not `import inspect`: importing the `inspect` command module sets this package's attribute
# `inspect`, which would shadow the standard library's module here.
from inspect import signature as _signature

from trailblaze import __version__, console
from trailblaze.sim.errors import InputError

COMMANDS = ("run", "scenarios", "inspect", "train", "eval", "bench", "sweep", "validate",
            "export", "view", "render", "study", "replay", "calibrate", "map", "margin")
"""The subcommands, in the order ``--help`` lists them."""
GROUPS = {"train": "learning", "eval": "learning", "export": "learning", "inspect": "recordings",
          "view": "recordings", "render": "recordings", "replay": "recordings"}
"""Commands that live in a sub-package of the CLI (by what they act on); the others sit here."""


def command_module(name: str) -> str:
    """The module that implements the subcommand ``name``."""
    group = GROUPS.get(name)
    return f"trailblaze.sim.cli.{group}.{name}" if group else f"trailblaze.sim.cli.{name}"

log = console.logger(__name__)
EPILOG = """examples:
  trailblaze scenarios                                         the shipped scenarios
  trailblaze run quick --rrd runs/quick.rrd                    one physics run, recorded
  trailblaze inspect runs/quick.rrd                            its summary, from the recording
  trailblaze sweep quick --seeds 0:8 --locomotion planar       many runs, one results table
  trailblaze eval --explorer frontier --episodes 100 --out runs/eval-frontier
  trailblaze train --reward sga --timesteps 400000 --out runs/train-sga
  trailblaze bench --json                                      throughput figures
  trailblaze -q run quick --json                               only the summary JSON
"""


class _Parser(argparse.ArgumentParser):
    """argparse, with bad-usage errors as one line and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        log.error(f"{self.prog}: error: {message} (see {self.prog} --help)")
        raise SystemExit(2)


def _verbosity_options(p: argparse.ArgumentParser, default: object) -> None:
    p.add_argument("-v", "--verbose", action="count", default=default,
                   help="more messages (-vv: debug)")
    p.add_argument("-q", "--quiet", action="count", default=default,
                   help="only warnings and errors; no progress bars")


def _examples_last(p: argparse.ArgumentParser) -> None:
    """A command whose description ends with its examples gets them after the options."""
    text = p.description or ""
    head, sep, tail = text.partition("\nexamples:\n")
    if sep and not p.epilog:
        p.description, p.epilog = head.rstrip() + "\n", "examples:\n" + tail


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The whole parser; subcommands with costly options (``train``) are only fully built
    when ``command`` names them."""
    parser = _Parser(
        prog="trailblaze",
        description="Validate safe graph-attention exploration policies on a simulated "
        "MuJoCo quadruped before they go on hardware.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"trailblaze {__version__}")
    _verbosity_options(parser, 0)
    common = argparse.ArgumentParser(add_help=False)
    _verbosity_options(common, argparse.SUPPRESS)  # also after the command: run -q ...
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        try:
            mod = importlib.import_module(command_module(name))
        except ModuleNotFoundError as err:
            if err.name and err.name.startswith(command_module(name)):
                continue  # not built yet
            raise
        add = mod.add_parser
        if "full" in _signature(add).parameters:
            p = add(_WithParents(sub, common), full=(command == name))
        else:
            p = add(_WithParents(sub, common))
        _examples_last(p)
        p.set_defaults(_run=mod.run)
    return parser


class _WithParents:
    """The subparsers action, handing every command the common options (``-v`` / ``-q``)."""

    def __init__(self, sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
        self._sub, self._common = sub, common

    def add_parser(self, name: str, **kwargs: object) -> argparse.ArgumentParser:
        kwargs.setdefault("parents", [self._common])
        return self._sub.add_parser(name, **kwargs)


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MPLBACKEND", "Agg")
    argv = sys.argv[1:] if argv is None else list(argv)
    console.setup(0)
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command)
    args = parser.parse_args(argv)
    console.setup(args.verbose - args.quiet)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except InputError as err:
        log.error(f"trailblaze {args.command}: error: {err}")
        return 2
    except KeyboardInterrupt:
        log.warning(f"trailblaze {args.command}: interrupted")
        return 130
    except BrokenPipeError:
        # The reader of stdout went away (``trailblaze run --json | head``): not an error of
        # the run, whose summary and recording are already written. Silence the flush at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0

