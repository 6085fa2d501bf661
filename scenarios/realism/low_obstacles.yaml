# low_obstacles: blocks lower than the LiDAR's scan plane, a hazard a 2-D LiDAR cannot see.
# The scan plane is the trunk origin (0.285 m) plus robot.lidar.mount_height_m (0.1 m), so the
# 0.12 m blocks never return a beam: the map shows their cells free, the safety filter lets the
# robot walk into them, and the run counts the touches (collisions) or ends in a fall.
# Compare a run of this file with --set arena.obstacles.boxes.height_m=0.6 (the blocks seen).
name: low_obstacles
seed: 0
arena:
  size_m: [8.0, 8.0]
  cell_size_m: 1.0
  obstacles:
    boxes: {height_m: 0.12}
    explicit:
      - {shape: box, center_m: [2.5, 4.5], half_extent_m: [0.3, 0.3]}
      - {shape: box, center_m: [4.5, 4.5], half_extent_m: [0.3, 0.3]}
      - {shape: box, center_m: [5.5, 2.5], half_extent_m: [0.3, 0.3]}
      - {shape: box, center_m: [3.5, 5.5], half_extent_m: [0.3, 0.3]}
  walls: {enabled: true, height_m: 1.0, thickness_m: 0.2}
robot:
  lidar: {beams: 360, range_m: 3.0, mount_height_m: 0.1}
start: [3, 3]
explorer: {name: tour}
locomotion: legged
limits:
  target_coverage: 0.9
  max_decisions: 40
  max_sim_time_s: 600.0
