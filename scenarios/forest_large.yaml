# forest_large: the paper's map-size robustness condition "125% larger than nominal":
# 75 x 75 m (2.25 x the nominal area) of 1 m cells. The paper does not give the obstacle
# count there; the nominal density is kept (45 x 2.25 = 101 cylinders, radius U[1, 3] m).
# 5 m LiDAR, 2500 decisions (the paper: > 90% coverage within 831 steps).
name: forest_large
seed: 0
arena:
  size_m: [75.0, 75.0]
  cell_size_m: 1.0
  obstacles:
    cylinders: {count: 101, radius_m: [1.0, 3.0], height_m: 1.0}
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
