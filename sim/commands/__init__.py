"""Subcommands of the ``trailblaze`` CLI, one module each (``add_parser`` and ``run``);
``options`` holds the scenario options that ``run`` and ``sweep`` share.

A command imports its machinery (MuJoCo, torch, Rerun) inside ``run``, not at the top: building
the parser for ``trailblaze --help`` or another command must not pay for it. Those are the only
imports of project modules inside functions besides torch-heavy ones; ``tests/test_architecture.py``
checks that none of them hides an import cycle."""

COMMANDS = ("run", "scenarios", "inspect", "train", "eval", "bench", "sweep", "validate",
            "export", "view", "render", "study", "margin")
