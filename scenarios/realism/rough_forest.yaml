# rough_forest: the paper's simulation setting (50 x 50 m, 45 cylinders, 5 m LiDAR) on rough
# ground: a seeded heightfield spanning 0-3 cm with bumps every 0.3 m (uneven floor, roots and
# mats), legged only. Obstacles and walls stand on the ground; falls are measured from the
# ground under the trunk, and knees, hips and trunk touch it (summary: ground_contacts). The
# 2-D LiDAR stays level, so it never sees the ground; everything else as in nominal.yaml.
name: rough_forest
seed: 0
arena:
  size_m: [50.0, 50.0]
  cell_size_m: 1.0
  obstacles:
    cylinders: {count: 45, radius_m: [1.0, 3.0], height_m: 1.0}
  walls: {enabled: true, height_m: 1.0, thickness_m: 0.2}
  terrain: {kind: rough, amplitude_m: 0.03, feature_m: 0.3}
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
