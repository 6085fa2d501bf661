"""Example plugin explorers: written against the public ``AgentView`` only (docs/PLUGINS.md)."""
