# quick: a small 8 x 8 m arena, 3 cylinders and 3 blocks each centred on a cell, a 3 m LiDAR,
# for the tests and the README demo. Not a paper experiment: it exercises the whole loop
# (LiDAR, map, explorer, safety filter, legged walking, recording) and reaches its coverage
# target in 10-15 decisions. Obstacles sit on cells so that every free cell centre leaves the
# robot room to stand (randomly offset obstacles make the legged robot bump and fall often;
# see docs/SCENARIOS.md).
name: quick
seed: 0
arena:
  size_m: [8.0, 8.0]
  cell_size_m: 1.0
  obstacles:
    cylinders: {count: 3, radius_m: [0.3, 0.45], height_m: 1.0, snap_to_cells: true}
    boxes: {count: 3, half_extent_m: [0.3, 0.45], height_m: 0.6, snap_to_cells: true}
  walls: {enabled: true, height_m: 1.0, thickness_m: 0.2}
robot:
  model: go1
  lidar: {beams: 360, range_m: 3.0, mount_height_m: 0.1}
start: random
explorer: {name: tour}
locomotion: legged
limits:
  target_coverage: 0.9
  max_decisions: 60
  max_sim_time_s: 600.0
  move_timeout_s: 15.0
recording:
  body_pose_rate_hz: 25.0
