"""Platform-agnostic explorer: grids, graphs, the GATv2 policy, the safety filter, rewards."""
