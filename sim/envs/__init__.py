"""The physics RL environments (Gymnasium and dm_env)."""
