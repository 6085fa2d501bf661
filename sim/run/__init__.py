"""Runs: scenario files, one physics episode, the runner, sweeps, recording."""
