"""Explorers: the interface every one of them implements, the classical baselines, the GNN
policy, and the registry that resolves a name to one."""
