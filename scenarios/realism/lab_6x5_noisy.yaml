# lab_6x5_noisy: the paper's large lab arena (6 x 5 m, 4 blocks, 2.12 m LiDAR) with the sensing
# a real Go1 has: dead-reckoning odometry (IMU gyro + body velocity, drifting), a noisy 2-D
# LiDAR (0.02 m range noise, 1 % dropout) whose scan plane tilts with the trunk, and 30 ms
# sensing latency; everything else as in lab_6x5.yaml (docs/SCENARIOS.md, "Sensing realism",
# gives the sources of the figures).
name: lab_6x5_noisy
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
  lidar: {beams: 360, range_m: 2.12, mount_height_m: 0.1, noise_std_m: 0.02, dropout: 0.01,
          tilt_with_body: true}
  localization: {mode: odometry}
  latency_s: 0.03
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
