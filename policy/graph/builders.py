"""Which graph builder an observation kind uses: one choice for the env, the trainer and the
explorer (none of them has to import another to build the graph a checkpoint was trained on).
"""

from __future__ import annotations

from typing import Protocol

from trailblaze.policy.graph import OBSERVATIONS
from trailblaze.policy.graph.extended import ExtendedGraphBuilder
from trailblaze.policy.graph.gain_clusters import UtilityGraphBuilder
from trailblaze.policy.graph.paper import GraphBuilder


class ObservationSpec(Protocol):
    """What picks a builder (``GridEnvConfig`` is one)."""

    observation: str
    max_frontiers: int
    k: int


def graph_builder(observation: str, max_frontiers: int = 256, k: int = 3) -> GraphBuilder:
    """The builder of ``observation`` (one of ``OBSERVATIONS``)."""
    if observation == "paper":
        return GraphBuilder(max_frontiers, k)
    if observation == "trailblaze":
        return ExtendedGraphBuilder(max_frontiers, k)
    if observation == "trailblaze-v2":
        return UtilityGraphBuilder(max_frontiers, k)
    raise ValueError(f"observation must be one of {', '.join(OBSERVATIONS)}; got {observation!r}")


def make_graph_builder(cfg: ObservationSpec) -> GraphBuilder:
    """The observation builder named by ``cfg.observation``."""
    return graph_builder(cfg.observation, cfg.max_frontiers, cfg.k)


def builder_for(meta: dict) -> GraphBuilder:
    """The observation builder a checkpoint was trained with (from its metadata)."""
    return graph_builder(str(meta.get("observation", "paper")),
                         int(meta.get("max_frontiers", 256)), int(meta.get("k", 3)))
