# quick_noisy: the quick scenario with the sensing a real Go1 has: dead-reckoning odometry
# (IMU gyro + body velocity, drifting), a noisy 2-D LiDAR that drops beams and tilts with the
# trunk, and 30 ms sensing latency (docs/SCENARIOS.md, "Sensing realism", gives the sources).
name: quick_noisy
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
  lidar: {beams: 360, range_m: 3.0, mount_height_m: 0.1, noise_std_m: 0.02, dropout: 0.01,
          quantization_m: 0.0, tilt_with_body: true}
  localization: {mode: odometry}
  latency_s: 0.03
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
