"""Gymnasium registration of the Trailblaze environments (ids and entry points only: cheap).

Gymnasium 1.x loads no plugins, so registration happens when ``trailblaze`` is imported.
"""

from __future__ import annotations

GRID_ENV_ID = "Trailblaze/GridExplore-v0"
"""The paper's grid world (``trailblaze.policy.gridworld.env.GridExploreEnv``)."""

PHYSICS_ENV_ID = "Trailblaze/ExplorePhysics-v0"
"""One decision of the MuJoCo robot per step (``trailblaze.sim.envs.gym_env``)."""

ENTRY_POINTS = {GRID_ENV_ID: "trailblaze.policy.gridworld.env:GridExploreEnv",
                PHYSICS_ENV_ID: "trailblaze.sim.envs.gym_env:ExplorePhysicsEnv"}


def register_envs() -> None:
    """Register every Trailblaze environment with Gymnasium (idempotent)."""
    import gymnasium as gym

    for env_id, entry in ENTRY_POINTS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry)
