# default: the pre-hardware gate shipped with trailblaze (`trailblaze validate EXPLORER`;
# docs/VALIDATE.md). The paper's lab arenas walked by the legged Go1, with a decision budget
# of one decision per cell (20 and 30: an explorer that needs more moves than the arena has
# cells is not ready), on both locomotion stacks (the Raibert trot and the convex MPC,
# docs/LOCOMOTION.md: the report flags a seed that passes on one and fails on the other),
# whole runs of the nominal 50 x 50 m forest driven planar (4 seeds), the quick arena
# with odometry, a noisy tilting LiDAR and 30 ms latency, legged (realism/quick_noisy),
# and a generated office floor (indoor/office, planar, 2 seeds).
name: default
description: >-
  Lab arenas 4 x 5 m and 6 x 5 m (legged, 10 seeds each, one decision per cell, on the
  Raibert and the MPC locomotion stacks), whole runs
  of the nominal forest (planar, 4 seeds), the quick arena with realistic sensing (legged,
  3 seeds), a generated office floor (planar, 2 seeds): no collision, no fall, no stuck move, no failed run; 95 % coverage.
runs:
  - {scenario: lab_4x5, seeds: "0:10", locomotion: legged, max_decisions: 20}
  - {scenario: lab_6x5, seeds: "0:10", locomotion: legged, max_decisions: 30}
  - {name: lab_4x5_mpc, scenario: lab_4x5, seeds: "0:10", locomotion: legged, controller: mpc,
     max_decisions: 20}
  - {name: lab_6x5_mpc, scenario: lab_6x5, seeds: "0:10", locomotion: legged, controller: mpc,
     max_decisions: 30}
  - {scenario: nominal, seeds: "0:4", locomotion: planar}
  - name: quick_noisy
    scenario: realism/quick_noisy
    seeds: "0:3"
    locomotion: legged
    criteria: {min_coverage: 0.90}
  - {name: indoor_office, scenario: indoor/office, seeds: "0:2", locomotion: planar}
criteria:
  max_collisions_per_run: 0
  max_falls: 0
  min_coverage: 0.95
  max_move_timeouts_per_run: 0
  max_error_runs: 0
