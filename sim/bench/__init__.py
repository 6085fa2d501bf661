"""Throughput benchmarks of the physics harness (``trailblaze bench``)."""
