"""One registry of explorer names: the name a user types resolves to an explorer here."""

from __future__ import annotations

from trailblaze.policy.explorers.base import Explorer
from trailblaze.policy.explorers.classical import FrontierExplorer, RandomExplorer
from trailblaze.policy.explorers.names import BASELINES, EXPLORER_NAMES, LEARNED

__all__ = ["BASELINES", "EXPLORER_NAMES", "LEARNED", "make_explorer"]

def make_explorer(name: str, **kwargs) -> Explorer:
    """An explorer by name: ``frontier``, ``random``, or a GNN (``sga``, ``sga-paper``, path)."""
    if name == "frontier":
        return FrontierExplorer()
    if name == "random":
        return RandomExplorer()
    from trailblaze.policy.explorers.gnn import (
        load_gnn_explorer,  # deferred: torch is heavy to import
    )

    return load_gnn_explorer(name, **kwargs)


