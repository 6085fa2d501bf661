"""Subcommands of the ``trailblaze`` CLI, one module each (``add_parser`` and ``run``)."""

COMMANDS = ("run", "inspect", "train", "eval", "bench", "sweep")
