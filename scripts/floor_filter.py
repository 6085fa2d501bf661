"""Phantom obstacles from the tilted LiDAR's floor returns on a slope, with the floor filter
measured from the plane under the feet (shipped) and from z = 0 (what it did before).

    python -m scripts.floor_filter [--seeds A:B] [--angle DEG] [--decisions N]

Legged runs of realism/rough turned into a 16 x 16 m arena on a slope (default 12 degrees),
the LiDAR tilting with the trunk and reaching 5 m; prints per seed and filter the status,
coverage and ``false_occupied_cells`` / ``false_free_cells`` of the final map, and the
totals as JSON on the last line.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from trailblaze.resources import shipped_scenarios
from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.scenario.loading import load_scenario, override
from trailblaze.sim.world import terrain


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0:5", help="seeds A:B (default 0:5)")
    ap.add_argument("--angle", type=float, default=12.0, help="slope, degrees (default 12)")
    ap.add_argument("--decisions", type=int, default=60, help="decision budget (default 60)")
    a = ap.parse_args()
    lo, hi = (int(v) for v in a.seeds.split(":"))
    path = shipped_scenarios()["realism/rough"]
    feet = terrain.SupportPlane.height
    totals: dict[str, dict[str, int]] = {}
    for name in ("feet", "z=0"):
        terrain.SupportPlane.height = feet if name == "feet" else (  # type: ignore[method-assign]
            lambda self, x, y: np.zeros_like(np.asarray(x, dtype=float)))
        tot = totals.setdefault(name, {"false_occupied_cells": 0, "false_free_cells": 0})
        for seed in range(lo, hi):
            s = override(load_scenario(path), {
                "seed": seed, "arena.size_m": [16.0, 16.0], "arena.terrain.kind": "slope",
                "arena.terrain.angle_deg": a.angle, "robot.lidar.range_m": 5.0,
                "robot.lidar.tilt_with_body": True, "arena.obstacles.cylinders.count": 8,
                "arena.obstacles.boxes.count": 8, "limits.max_decisions": a.decisions})
            got = run_scenario(s, scenario_path=path, handle_signals=False).summary
            for k in tot:
                tot[k] += got[k]
            print(f"{name:7s} seed {seed}: {got['status']:15s} coverage {got['coverage']:.3f} "
                  f"decisions {got['decisions']:3d} false_occupied {got['false_occupied_cells']:3d}"
                  f" false_free {got['false_free_cells']:3d}", flush=True)
    terrain.SupportPlane.height = feet  # type: ignore[method-assign]
    print(json.dumps({"angle_deg": a.angle, "seeds": a.seeds, "totals": totals}))


if __name__ == "__main__":
    main()
