# nominal: the paper's simulation setting (Table "Parameters"): a 50 x 50 m arena of 1 m
# cells with 45 cylinders of radius U[1, 3] m, a 5 m 360-degree LiDAR, coverage target
# rho* = 0.98 and a budget of n_s* = 2500 decisions, here walked by the legged Go1.
name: nominal
seed: 0
arena:
  size_m: [50.0, 50.0]
  cell_size_m: 1.0
  obstacles:
    cylinders: {count: 45, radius_m: [1.0, 3.0], height_m: 1.0}
  walls: {enabled: true, height_m: 1.0, thickness_m: 0.2}
robot:
  model: go1
  lidar: {beams: 360, range_m: 5.0, mount_height_m: 0.1}
start: random
explorer: {name: tour}
locomotion: legged
limits:
  target_coverage: 0.98
  max_decisions: 2500
  max_sim_time_s: 20000.0
  move_timeout_s: 20.0
recording:
  body_pose_rate_hz: 10.0
