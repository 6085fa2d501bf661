"""Scenarios: the strictly validated file model, loading with overrides, provenance."""
