"""Commands on recordings: inspect, view, render, and replay of a robot's own log."""
