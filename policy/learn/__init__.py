"""Learning: the Gymnasium grid world, the eight rewards, GATv2 networks, numpy inference,
PPO, imitation, checkpoints and training."""
