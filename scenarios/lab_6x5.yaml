# lab_6x5: the paper's lab experiment, large arena (the one in its photo): 6 x 5 m of 1 m
# cells, box obstacles standing in for the LEGO blocks (0.7-0.9 m blocks, each centred on a
# cell), the LiDAR range cut to 2.12 m so that each scan only tells the traversability of
# the neighbouring cells. Not walled: the lab arena was outlined on the floor (the safety
# filter keeps the robot inside the grid).
name: lab_6x5
seed: 0
arena:
  size_m: [6.0, 5.0]
  cell_size_m: 1.0
  obstacles:
    boxes: {count: 4, half_extent_m: [0.35, 0.45], height_m: 0.5, snap_to_cells: true}
  walls: {enabled: false}
  # Every free cell reachable: a draw with a cell boxed in by blocks and the arena's edge
  # (no way in, 4-connected) is drawn again; it capped coverage below the target
  # (seeds 103, 116, 119 of 100-129: 25 of 26 free cells reachable).
  connected_free: true
robot:
  model: go1
  lidar: {beams: 360, range_m: 2.12, mount_height_m: 0.1}
start: random
explorer: {name: tour}
locomotion: legged
limits:
  target_coverage: 0.98
  max_decisions: 150
  max_sim_time_s: 1800.0
  move_timeout_s: 20.0
recording:
  body_pose_rate_hz: 25.0
