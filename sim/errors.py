"""The one error type a user can cause: reported as one line naming file and field, exit 2."""

from __future__ import annotations


class InputError(Exception):
    """Bad user input. ``str(err)`` is the whole one-line message shown to the user."""

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None):
        where = ": ".join(p for p in (file, field) if p)
        super().__init__(f"{where}: {message}" if where else message)
        self.file = file
        self.field = field
