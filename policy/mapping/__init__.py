"""From rays to a map the explorer can trust: grids, worlds, occupancy, frontiers, clearance,
moves and the safety filter. Platform-agnostic: no MuJoCo here."""
