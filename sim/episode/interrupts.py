"""SIGINT / SIGTERM while a run or a sweep is in progress: the first asks to stop, a second
one raises KeyboardInterrupt (stop now). One guard for the runner and the sweep parent."""

from __future__ import annotations

import signal
import threading
from typing import Any

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class SignalGuard:
    """Context manager: while inside, the first signal sets ``event`` (and ``name``), a second
    raises KeyboardInterrupt; the previous handlers come back on exit.

    Handlers can only be installed in the main thread; elsewhere, or with ``active=False``,
    the guard does nothing and ``requested`` stays False unless ``event`` is set by others.
    """

    def __init__(self, event: threading.Event | None = None, active: bool = True) -> None:
        self.event = event if event is not None else threading.Event()
        self.name = ""
        """The first signal's name (``SIGINT``...), empty before one came."""
        self.active = active and threading.current_thread() is threading.main_thread()
        self._old: dict[int, Any] = {}

    @property
    def requested(self) -> bool:
        """A stop was asked for."""
        return self.event.is_set()

    def __enter__(self) -> SignalGuard:
        if self.active:
            for sig in _SIGNALS:
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum: int, _frame: Any) -> None:
        if self.event.is_set():
            raise KeyboardInterrupt
        self.name = signal.Signals(signum).name
        self.event.set()

    def __exit__(self, *exc: object) -> None:
        for sig, h in self._old.items():
            signal.signal(sig, h)
        self._old.clear()
