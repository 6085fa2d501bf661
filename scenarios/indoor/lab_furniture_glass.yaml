# lab_furniture_glass: a generated lab floor, 16 x 12 m of 0.5 m cells, with the hazards a
# 2-D LiDAR meets indoors: tables (1.2 x 0.7 m, tops at 0.72 m) and chairs (seats at 0.45 m)
# on 1.5 cm legs that the beams can pass between, glass panes in the room walls (no return),
# a third of the walls dark (returns only within 2 m, a dark wall drops out of a scan as a
# whole with probability 0.3) and one room in four behind a door the body does not fit.
# A test of what the robot cannot see, not a setting it is expected to pass (docs/WORLDS.md).
name: lab_furniture_glass
seed: 0
arena:
  kind: indoor
  size_m: [16.0, 12.0]
  cell_size_m: 0.5
  indoor:
    corridor_m: 2.0
    room_m: [4.0, 6.0]
    door_m: 1.5
    narrow_doors: 0.25
    furniture: {tables_per_room: [1, 2], chairs_per_table: 2, leg_radius_m: 0.015}
    glass_panels: 2
    dark: {fraction: 0.33, range_m: 2.0, dropout: 0.3}
robot:
  model: go1
  lidar: {beams: 360, range_m: 5.0, mount_height_m: 0.1}
start: random
explorer: {name: tour}
locomotion: legged
limits:
  target_coverage: 0.9
  max_decisions: 600
  max_sim_time_s: 3600.0
  move_timeout_s: 20.0
