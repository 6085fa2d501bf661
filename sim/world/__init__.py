"""The world around the robot: procedural MJCF arenas, the MuJoCo LiDAR, collisions."""
