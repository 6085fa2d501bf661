"""The platform-agnostic explorer (``trailblaze.policy``): mapping, graphs, explorers,
learning and evaluation. Never imports MuJoCo, Rerun or ``trailblaze.sim``."""
