# default: THE go/no-go before hardware (`trailblaze validate EXPLORER`; docs/VALIDATE.md).
# A policy passes it or is not ready: the paper's ideal lab arenas walked by the legged Go1
# (a decision budget of one decision per cell: an explorer that needs more moves than the
# arena has cells is not ready), whole runs of the nominal 50 x 50 m forest driven planar (a
# large arena, so a policy that only works in small rooms cannot pass), and the
# hardware-like scenarios legged: every realism knob at a Go1's figures (hardware_like), the
# lab arenas and the quick arena with odometry, a noisy tilting LiDAR and latency. The lab
# arenas run on both legged locomotion stacks (the Raibert trot and the convex MPC,
# docs/LOCOMOTION.md: the report flags a seed that passes on one and fails on the other), and
# a generated office floor (indoor/office, planar) stands for the buildings users deploy in.
# `--suite quick` is the minute-long smoke test; `--suite hardware` adds terrain.
# Add an entry as one more item of `runs` (a scenario, seeds, locomotion).
name: default
description: >-
  The go/no-go: lab arenas 4 x 5 m and 6 x 5 m (legged, 10 seeds each on each of the two
  locomotion stacks, one decision per cell), a generated office floor (planar, 2 seeds), whole runs of the nominal 50 x 50 m forest (planar, 4 seeds), hardware_like (legged,
  5 seeds), the lab arenas with realistic sensing (legged, 3 seeds each) and the quick arena
  with realistic sensing (legged, 3 seeds): no collision, no fall, no stuck run, no stuck
  move, no failed run; 95 % coverage (90 % on the quick arena).
runs:
  - {scenario: lab_4x5, seeds: "0:10", locomotion: legged, max_decisions: 20}
  - {scenario: lab_6x5, seeds: "0:10", locomotion: legged, max_decisions: 30}
  - {name: lab_4x5_mpc, scenario: lab_4x5, seeds: "0:10", locomotion: legged, controller: mpc,
     max_decisions: 20}
  - {name: lab_6x5_mpc, scenario: lab_6x5, seeds: "0:10", locomotion: legged, controller: mpc,
     max_decisions: 30}
  - {scenario: nominal, seeds: "0:4", locomotion: planar}
  - {scenario: realism/hardware_like, seeds: "0:5", locomotion: legged}
  - {scenario: realism/lab_4x5_noisy, seeds: "0:3", locomotion: legged, max_decisions: 40}
  - {scenario: realism/lab_6x5_noisy, seeds: "0:3", locomotion: legged, max_decisions: 60}
  - name: quick_noisy
    scenario: realism/quick_noisy
    seeds: "0:3"
    locomotion: legged
    criteria: {min_coverage: 0.90}
  - {name: indoor_office, scenario: indoor/office, seeds: "0:2", locomotion: planar}
criteria:
  max_collisions_per_run: 0
  max_falls: 0
  max_stuck_runs: 0
  min_coverage: 0.95
  max_move_timeouts_per_run: 0
  max_error_runs: 0
