"""The exploration graph the GATv2 policy reads: the paper's (``paper``) and ours (``extended``).

``OBSERVATIONS`` names them; ``builders.make_graph_builder`` / ``builders.builder_for`` pick
the builder of a config or a checkpoint (one home for the choice, importable without torch).
"""

OBSERVATIONS = ("paper", "trailblaze")
"""Observation kinds: ``paper`` (``graph.paper``) and ``trailblaze`` (``graph.extended``)."""
