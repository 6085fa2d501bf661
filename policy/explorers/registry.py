"""One registry of explorer names: the name a user types resolves to an explorer here."""

from __future__ import annotations

from trailblaze.policy.explorers.base import Explorer
from trailblaze.policy.explorers.classical import FrontierExplorer, RandomExplorer
from trailblaze.policy.explorers.mmpf import MMPFExplorer
from trailblaze.policy.explorers.names import BASELINES, EVAL_ONLY, EXPLORER_NAMES, LEARNED
from trailblaze.policy.explorers.oracle import OracleExplorer
from trailblaze.policy.explorers.plugin import is_plugin_spec, load_plugin
from trailblaze.policy.explorers.tour import TourExplorer
from trailblaze.policy.explorers.utility import UtilityFrontierExplorer

__all__ = ["BASELINES", "EVAL_ONLY", "EXPLORER_NAMES", "LEARNED", "make_explorer"]

_CLASSICAL: dict[str, type[Explorer]] = {
    "frontier": FrontierExplorer,
    "utility": UtilityFrontierExplorer,
    "mmpf": MMPFExplorer,
    "random": RandomExplorer,
    "tour": TourExplorer,
}
assert tuple(_CLASSICAL) == BASELINES, "policy/explorers/names.py lists the classical names"


def make_explorer(name: str, **kwargs) -> Explorer:
    """An explorer by name: a baseline (``frontier``, ``utility``, ``mmpf``, ``random``,
    ``tour``; with keyword parameters for ``utility`` (``lam``, ``range_m``), ``mmpf``
    (``k_attract``, ``link``, ``river``) and ``tour`` (``cluster_extent``, ``lam``,
    ``max_nodes``, ``prize``, ``replan``, ``gain``, ``standoff``), their tuned defaults
    otherwise), or a GNN (``sga``,
    ``sga-paper``, a checkpoint path; ``greedy``), an exported ``*.onnx`` policy
    (``greedy``), or a plugin ``package.module:attr`` / ``path/file.py:attr``
    (``policy/explorers/plugin.py``; keywords ignored; raises ``PluginLoadError``).
    ``oracle``: eval only (``OracleExplorer`` needs ``bind_world``, the true map)."""
    if name == "oracle":
        return OracleExplorer(**{k: v for k, v in kwargs.items() if k != "greedy"})
    if name in _CLASSICAL:
        cls = _CLASSICAL[name]
        if name in ("frontier", "random"):
            return cls()
        return cls(**{k: v for k, v in kwargs.items() if k != "greedy"})
    if name.endswith(".onnx"):  # an exported policy (trailblaze export), run by onnxruntime
        from trailblaze.policy.explorers.onnx import OnnxExplorer

        return OnnxExplorer(name, greedy=bool(kwargs.get("greedy", False)))
    if is_plugin_spec(name):
        return load_plugin(name)
    from trailblaze.policy.explorers.gnn import (
        load_gnn_explorer,  # deferred: torch is heavy to import
    )

    return load_gnn_explorer(name, **kwargs)
