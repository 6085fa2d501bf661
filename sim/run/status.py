"""How a physics run can end, and the exit code of each ending (DESIGN.md)."""

from __future__ import annotations

STATUSES = ("target_reached", "budget_spent", "fell", "interrupted", "error")
"""Every status a run summary can carry."""
EXIT_CODES = {"target_reached": 0, "budget_spent": 0, "fell": 1, "error": 1, "interrupted": 130}
"""Exit code per status (interrupted uses the shell's 128 + SIGINT)."""
FINISHED = tuple(s for s in STATUSES if s not in ("interrupted", "error"))
"""Statuses of a run that ended on its own (the ones a sweep's quartiles are taken over)."""
