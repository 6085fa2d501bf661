"""Trailblaze simulation package."""
