# nominal_noisy: the paper's simulation setting (50 x 50 m, 45 cylinders, 5 m LiDAR) with the
# sensing a real Go1 has: dead-reckoning odometry (IMU gyro + body velocity, drifting), a noisy
# 2-D LiDAR (0.02 m range noise, 1 % dropout) whose scan plane tilts with the trunk, and 30 ms
# sensing latency; everything else as in nominal.yaml (docs/SCENARIOS.md, "Sensing realism",
# gives the sources of the figures).
name: nominal_noisy
seed: 0
arena:
  size_m: [50.0, 50.0]
  cell_size_m: 1.0
  obstacles:
    cylinders: {count: 45, radius_m: [1.0, 3.0], height_m: 1.0}
  walls: {enabled: true, height_m: 1.0, thickness_m: 0.2}
robot:
  model: go1
  lidar: {beams: 360, range_m: 5.0, mount_height_m: 0.1, noise_std_m: 0.02, dropout: 0.01,
          tilt_with_body: true}
  localization: {mode: odometry}
  latency_s: 0.03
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
