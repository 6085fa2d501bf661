"""The ``trailblaze`` command line: one subcommand per module in ``trailblaze.sim.commands``.

Exit codes (docs/DESIGN.md): 0 the job completed, 1 it ended abnormally (robot fell, physics
diverged), 2 bad input (one line naming the file / option and the allowed values).
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import os
import sys

from trailblaze.sim.commands import COMMANDS
from trailblaze.sim.errors import InputError

EPILOG = """examples:
  trailblaze run scenarios/quick.yaml --rrd runs/quick.rrd   one physics run, recorded
  trailblaze inspect runs/quick.rrd                            its summary, from the recording
  trailblaze eval --explorer frontier --episodes 100 --out runs/eval-frontier
  trailblaze train --reward sga --timesteps 400000 --out runs/train-sga
  trailblaze bench --json                                      throughput figures
"""


class _Parser(argparse.ArgumentParser):
    """argparse, with bad-usage errors as one line and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        raise SystemExit(2)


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
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        try:
            mod = importlib.import_module(f"trailblaze.sim.commands.{name}")
            if "full" in inspect.signature(mod.add_parser).parameters:
                p = mod.add_parser(sub, full=(command == name))
            else:
                p = mod.add_parser(sub)
        except ModuleNotFoundError as err:
            if err.name and err.name.startswith("trailblaze.sim.commands"):
                continue  # not built yet
            raise
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MPLBACKEND", "Agg")
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command)
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except InputError as err:
        sys.stderr.write(f"trailblaze {args.command}: error: {err}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(f"trailblaze {args.command}: interrupted\n")
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
