"""Subcommands of the ``trailblaze`` CLI, one module each (``add_parser`` and ``run``);
``options`` holds the scenario options that ``run`` and ``sweep`` share."""

COMMANDS = ("run", "scenarios", "inspect", "train", "eval", "bench", "sweep")
