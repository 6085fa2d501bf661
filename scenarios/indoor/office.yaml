# office: a generated office floor, 20 x 12 m of 0.5 m cells: a 2 m corridor along x with
# rooms 3-5 m wide on both sides, each with a 1.5 m door onto it; walls 1 m high. No hazard
# (furniture, glass, dark walls, low obstacles: see lab_furniture_glass and docs/WORLDS.md).
# Every seed draws another floor plan.
name: office
seed: 0
arena:
  kind: indoor
  size_m: [20.0, 12.0]
  cell_size_m: 0.5
  indoor: {corridor_m: 2.0, room_m: [3.0, 5.0], wall_height_m: 1.0, door_m: 1.5}
robot:
  model: go1
  lidar: {beams: 360, range_m: 5.0, mount_height_m: 0.1}
start: random
explorer: {name: tour}
locomotion: legged
limits:
  target_coverage: 0.98
  max_decisions: 800
  max_sim_time_s: 3600.0
  move_timeout_s: 20.0
