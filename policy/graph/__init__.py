"""The exploration graph the GATv2 policy reads: the paper's (``paper``) and ours (``extended``).

``OBSERVATIONS`` names them; ``builders.make_graph_builder`` / ``builders.builder_for`` pick
the builder of a config or a checkpoint (one home for the choice, importable without torch).
"""

OBSERVATIONS = ("paper", "trailblaze", "trailblaze-v2")
"""Observation kinds: ``paper`` (``graph.paper``), ``trailblaze`` (``graph.extended``) and
``trailblaze-v2`` (``graph.utility``: plus information gain and clusters)."""
