# default: the pre-hardware gate shipped with trailblaze (`trailblaze validate EXPLORER`;
# docs/VALIDATE.md). The paper's lab arenas walked by the legged Go1, with a decision budget
# of one decision per cell (20 and 30: an explorer that needs more moves than the arena has
# cells is not ready), and the nominal 50 x 50 m forest driven planar for its first 150
# decisions. Nearest frontier passes it in about 2.5 minutes on 2 shared cores.
#
# The forest entry is bounded on purpose: over whole runs nearest frontier and the shipped
# sga still touch cylinders in most nominal seeds (docs/VALIDATE.md, "What the default suite
# covers"), and the collision criterion stays at zero. Widen it (seeds 0:10 and beyond, no
# decision bound) once the zero-collision work on the forest lands.
name: default
description: >-
  Lab arenas 4 x 5 m and 6 x 5 m (legged, 10 seeds each, one decision per cell), the
  nominal forest (planar, 6 seeds, first 150 decisions): no collision, no fall, no stuck
  move, no failed run; 95 % coverage in the labs, 30 % of the forest.
runs:
  - {scenario: lab_4x5, seeds: "0:10", locomotion: legged, max_decisions: 20}
  - {scenario: lab_6x5, seeds: "0:10", locomotion: legged, max_decisions: 30}
  - name: nominal_first150
    scenario: nominal
    seeds: "0:6"
    locomotion: planar
    max_decisions: 150
    criteria: {min_coverage: 0.30}
  # The realism scenarios (sensor noise, slippery floors...) are another issue's and not
  # shipped yet; add them here when they are, e.g.
  # - {scenario: realism/lab_6x5_noisy, seeds: "0:10", locomotion: legged, max_decisions: 30}
criteria:
  max_collisions_per_run: 0
  max_falls: 0
  min_coverage: 0.95
  max_move_timeouts_per_run: 0
  max_error_runs: 0
