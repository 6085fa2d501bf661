"""One `hardware_like` run with every push a velocity change of exactly V m/s, the trot's
touchdown feedback gain (``GaitParams.raibert_gain_s``, shipped 0.12 s) set to G for the run:
an experiment on push recovery, not a shipped setting (docs/REMEASURED.md).

    python -m scripts.push_gain V SEED G      # e.g. 0.65625 0 0.17 (sqrt(h / g) of the trot)

Prints: push, seed, gain, status, coverage, fall cause, decisions.
"""

from __future__ import annotations

import sys


def main(argv: list[str]) -> int:
    v, seed, gain = float(argv[0]), int(argv[1]), float(argv[2])
    from trailblaze.sim.go1 import gait

    defaults = list(gait.GaitParams.__init__.__defaults__)
    defaults[4] = gain  # period, duty, swing height, leg height, raibert_gain_s, stance width
    gait.GaitParams.__init__.__defaults__ = tuple(defaults)
    assert gait.GaitParams().raibert_gain_s == gain

    from trailblaze.sim.episode.runner import run_scenario
    from trailblaze.sim.scenario.loading import load_scenario, override, resolve_scenario

    path = resolve_scenario("realism/hardware_like")
    sc = override(load_scenario(path), {"seed": seed, "randomize.push.velocity_mps": [v, v]})
    s = run_scenario(sc, scenario_path=path, handle_signals=False).summary
    cause = (s.get("fall") or {}).get("cause")
    print(v, seed, gain, s["status"], round(s["coverage"], 3), cause, s["decisions"], flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
