"""How a physics run can end, and the exit code of each ending (docs/DESIGN.md).

The statuses and exit codes are defined once, with the summary contract, in
``trailblaze.contracts``; this module names the run-side groupings of them.
"""

from __future__ import annotations

from trailblaze.contracts import EXIT_CODES, STATUSES

__all__ = ["EXIT_CODES", "FINISHED", "STATUSES"]

FINISHED = tuple(s for s in STATUSES if s not in ("interrupted", "error"))
"""Statuses of a run that ended on its own (the ones a sweep's quartiles are taken over)."""
