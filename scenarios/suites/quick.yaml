# quick: the minute-long smoke test (`trailblaze validate EXPLORER --suite quick`;
# docs/VALIDATE.md). NOT the go/no-go: it has no large arena and few seeds, so passing it
# says the explorer runs and is not obviously broken; the default suite is the decision.
name: quick
description: >-
  Smoke test, not the go/no-go: the lab arenas (legged 4 x 5 m, planar 6 x 5 m, 2 seeds
  each, one decision per cell) and the quick arena with realistic sensing (legged, 2
  seeds): no collision, no fall, no stuck run, no failed run; 95 % coverage (90 % on the
  quick arena).
runs:
  - {scenario: lab_4x5, seeds: "0:2", locomotion: legged, max_decisions: 20}
  - {scenario: lab_6x5, seeds: "0:2", locomotion: planar, max_decisions: 30}
  - name: quick_noisy
    scenario: realism/quick_noisy
    seeds: "0:2"
    locomotion: legged
    criteria: {min_coverage: 0.90}
criteria:
  max_collisions_per_run: 0
  max_falls: 0
  max_stuck_runs: 0
  min_coverage: 0.95
  max_move_timeouts_per_run: 0
  max_error_runs: 0
