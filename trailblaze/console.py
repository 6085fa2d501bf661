"""How every command talks to the user: ``logging`` for messages, progress bars on a terminal.

``setup(verbosity)`` is called once by the CLI (``-v`` / ``-q``); library code only logs
through ``logger(__name__)`` and draws bars through ``progress``, which stays silent when
stderr is not a terminal, so log files get no carriage returns.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Iterable
from typing import Any, TypeVar

T = TypeVar("T")
ROOT_LOGGER = "trailblaze"


def logger(name: str = ROOT_LOGGER) -> logging.Logger:
    """The logger of a module (``logger(__name__)``), under the ``trailblaze`` root."""
    return logging.getLogger(name if name.startswith(ROOT_LOGGER) else f"{ROOT_LOGGER}.{name}")


def setup(verbosity: int = 0) -> None:
    """Messages to stderr: WARNING and up at -1 (``-q``), INFO at 0, DEBUG at 1+ (``-v``)."""
    level = logging.WARNING if verbosity < 0 else logging.INFO if verbosity == 0 else logging.DEBUG
    root = logging.getLogger(ROOT_LOGGER)
    for h in list(root.handlers):
        if getattr(h, "_trailblaze", False):
            root.removeHandler(h)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s" if verbosity <= 0
                                           else "%(levelname)s %(name)s: %(message)s"))
    handler._trailblaze = True  # type: ignore[attr-defined]
    root.addHandler(handler)
    root.setLevel(level)
    root.propagate = False


def interactive() -> bool:
    """True when stderr is a terminal (a person is watching) and bars are wanted."""
    return bool(getattr(sys.stderr, "isatty", lambda: False)()) and (
        logging.getLogger(ROOT_LOGGER).getEffectiveLevel() <= logging.INFO)


def progress(iterable: Iterable[T] | None = None, **kwargs: Any) -> Any:
    """A tqdm bar on stderr, disabled when stderr is no terminal or under ``-q``."""
    from tqdm.auto import tqdm

    kwargs.setdefault("disable", not interactive())
    kwargs.setdefault("file", sys.stderr)
    kwargs.setdefault("dynamic_ncols", True)
    return tqdm(iterable, **kwargs)
