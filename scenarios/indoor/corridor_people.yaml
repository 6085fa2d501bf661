# corridor_people: a generated office floor, 20 x 8 m of 0.5 m cells, rooms on one side of
# a 2.5 m corridor, with two people walking routes through it (0.5-1.4 m/s, pausing 0.5-3 s
# at each end). The robot sees them only by LiDAR; touching one counts in the summary's
# people_collisions. The map forgets hits where later beams pass (mapping.clear_dynamic), so
# a person's trail of hits fades instead of closing doorways for good (docs/WORLDS.md).
name: corridor_people
seed: 0
arena:
  kind: indoor
  size_m: [20.0, 8.0]
  cell_size_m: 0.5
  indoor: {corridor_m: 2.5, room_m: [3.0, 5.0], door_m: 1.5}
  people: {count: 2, speed_mps: [0.5, 1.4], pause_s: [0.5, 3.0]}
robot:
  model: go1
  lidar: {beams: 360, range_m: 5.0, mount_height_m: 0.1}
start: random
explorer: {name: tour}
locomotion: legged
mapping: {clear_dynamic: true}
limits:
  target_coverage: 0.98
  max_decisions: 600
  max_sim_time_s: 3600.0
  move_timeout_s: 20.0
