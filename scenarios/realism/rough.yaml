# rough: the quick arena on rough ground (a seeded heightfield spanning 0-3 cm, bumps every
# 0.3 m). Obstacles and walls stand on the ground; falls are measured from the ground under the
# trunk (a downward ray), and knees, hips and trunk touch the ground (summary: ground_contacts).
# The 2-D LiDAR never sees the ground. Other kinds: --set arena.terrain.kind=slope|steps.
name: rough
seed: 0
arena:
  size_m: [8.0, 8.0]
  cell_size_m: 1.0
  obstacles:
    cylinders: {count: 3, radius_m: [0.3, 0.45], height_m: 1.0, snap_to_cells: true}
    boxes: {count: 3, half_extent_m: [0.3, 0.45], height_m: 0.6, snap_to_cells: true}
  terrain: {kind: rough, amplitude_m: 0.03}
robot:
  lidar: {beams: 360, range_m: 3.0, mount_height_m: 0.1}
explorer: {name: tour}
locomotion: legged
limits:
  target_coverage: 0.9
  max_decisions: 60
  max_sim_time_s: 600.0
