"""MJCF data (the Go1-like robot), installed as package data of ``trailblaze.assets``."""
