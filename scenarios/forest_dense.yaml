# forest_dense: the paper's obstacle-density robustness condition: the nominal 50 x 50 m
# arena with 45% more cylinders (65 instead of 45, radius U[1, 3] m), 5 m LiDAR, 2500
# decisions (the paper still reports > 80% coverage there).
name: forest_dense
seed: 0
arena:
  size_m: [50.0, 50.0]
  cell_size_m: 1.0
  obstacles:
    cylinders: {count: 65, radius_m: [1.0, 3.0], height_m: 1.0}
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
