"""How fast a touching foot moves in normal legged walking: the baseline of ``falls.SLIP_M_S``.

    python -m scripts.foot_slip [SCENARIO] [SEEDS] [DECISIONS]

Legged runs of SCENARIO (default quick) with the frontier explorer, seeds 0..SEEDS-1 (default
2), at most DECISIONS decisions (default 12); after every decision ``FallWatch.explain`` reads
the last second, so the figures are the run's largest touching-foot speed between two control
steps and the largest least-squares trunk tilt rate. Prints one JSON line per seed.
"""

from __future__ import annotations

import json
import sys

from trailblaze.resources import shipped_scenarios
from trailblaze.sim.episode import runner as R
from trailblaze.sim.episode.build import load_explorer
from trailblaze.sim.episode.summary import RunState
from trailblaze.sim.scenario.loading import load_scenario, override


def main(name: str = "quick", seeds: int = 2, decisions: int = 12) -> None:
    for seed in range(seeds):
        sc = override(load_scenario(shipped_scenarios()[name]), {
            "explorer.name": "frontier", "locomotion": "legged", "seed": seed,
            "limits.max_decisions": decisions})
        arena, start, rng_explorer, rng_sensing = R.build_setting(sc, sensing=True)
        explorer = load_explorer(sc, name, None)
        explorer.reset(rng_explorer)
        st = RunState(sc, arena, start)
        robot = R.make_robot(st, explorer, None, rng_sensing)
        ep = R.start_episode(st, robot)
        slip, rate = 0.0, 0.0
        while ep is not None and not R.finished(st):
            if R.decide(st, robot, int(explorer.act(ep.view()))).ended:
                break
            ev = st.fall_watch.explain(float(robot.data.time), "", [], None)["evidence"]
            slip = max(slip, ev["max_slip_m_s"] or 0.0)
            rate = max(rate, ev["tilt_rate_rad_s"])
        print(json.dumps({"scenario": name, "seed": seed, "status": st.status,
                          "decisions": st.decisions, "max_touching_foot_m_s": round(slip, 3),
                          "max_tilt_rate_rad_s": round(rate, 4)}))


if __name__ == "__main__":
    a = sys.argv[1:]
    main(a[0] if a else "quick", int(a[1]) if len(a) > 1 else 2,
         int(a[2]) if len(a) > 2 else 12)
