"""The explorer names a user can type, defined once (no heavy imports: the CLI's help and the
scenario model read them; ``registry`` resolves them)."""

from __future__ import annotations

LEARNED = ("sga", "sga-paper", "gnn-tour")
"""Names of the shipped learned policies (a checkpoint each in ``policy/checkpoints``)."""
BASELINES = ("frontier", "utility", "mmpf", "random", "tour")
"""Names of the classical explorers (docs/EXPLORER.md, "Classical baselines")."""
EXPLORER_NAMES = LEARNED + BASELINES
"""Every explorer a user can name (besides a checkpoint path)."""
EVAL_ONLY = ("oracle",)
"""References that know the true map: ``trailblaze eval`` runs them, nothing else does."""
