"""The Go1-like quadruped: element names and figures, the MJCF model, leg IK, gait, walker."""
