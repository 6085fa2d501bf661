# hardware: the gate before a real Go1 (`trailblaze validate EXPLORER --suite hardware`;
# docs/VALIDATE.md). What the default suite checks in an ideal world, here with the failures
# a real robot meets (scenarios/realism/): the lab arena with every realism knob at a Go1's
# figures (hardware_like: odometry, a noisy tilting LiDAR, latency, IMU / encoder noise, the
# motor's torque-speed line, randomized payload / friction / motors, pushes, a 1 cm rough
# floor), both lab arenas with the sensing a real Go1 has, and the quick arena on rough
# ground, a 5-degree slope and a 5 cm step, all legged. Blocks lower than the LiDAR plane
# (realism/low_obstacles) are left out: no 2-D LiDAR sees them, so every explorer fails
# there; validate that hazard on its own. Every entry's LiDAR takes its time and has a blind
# zone as an RPLIDAR A2 does (scan_period_s 0.1 at its typical 10 Hz; min_range_m 0.15, its
# datasheet's), and the noisy labs' dropouts come in runs of 4 beams (judgement;
# hardware_like sets the same in its file). A few minutes on 2 cores.
name: hardware
description: >-
  hardware_like (legged, 10 seeds), the lab arenas with odometry, noisy tilting LiDAR and
  latency (legged, 5 seeds each), the quick arena on rough ground, a slope and a step
  (legged, 3 seeds each): no collision, no fall, no stuck move, no failed run; 95 % coverage
  (90 % on the quick arena, its own target).
runs:
  - {scenario: realism/hardware_like, seeds: "0:10", locomotion: legged}
  - {scenario: realism/lab_4x5_noisy, seeds: "0:5", locomotion: legged, max_decisions: 40,
     set: {robot.lidar.scan_period_s: 0.1, robot.lidar.min_range_m: 0.15,
           robot.lidar.dropout_run_beams: 4}}
  - {scenario: realism/lab_6x5_noisy, seeds: "0:5", locomotion: legged, max_decisions: 60,
     set: {robot.lidar.scan_period_s: 0.1, robot.lidar.min_range_m: 0.15,
           robot.lidar.dropout_run_beams: 4}}
  - name: rough
    scenario: realism/rough
    seeds: "0:3"
    locomotion: legged
    set: {robot.lidar.scan_period_s: 0.1, robot.lidar.min_range_m: 0.15}
    criteria: {min_coverage: 0.90}
  - name: slope
    scenario: realism/rough
    seeds: "0:3"
    locomotion: legged
    set: {arena.terrain.kind: slope, robot.lidar.scan_period_s: 0.1,
          robot.lidar.min_range_m: 0.15}
    criteria: {min_coverage: 0.90}
  - name: step
    scenario: realism/rough
    seeds: "0:3"
    locomotion: legged
    set: {arena.terrain.kind: steps, robot.lidar.scan_period_s: 0.1,
          robot.lidar.min_range_m: 0.15}
    criteria: {min_coverage: 0.90}
criteria:
  max_collisions_per_run: 0
  max_falls: 0
  min_coverage: 0.95
  max_move_timeouts_per_run: 0
  max_error_runs: 0
