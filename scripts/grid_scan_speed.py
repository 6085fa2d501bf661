"""Times the fused grid scan against ``GridLidar.scan`` + ``integrate`` in one process, alternating.

Scans from every third free cell of one nominal world onto fresh maps, checks the maps are
equal and prints microseconds per scan (CPU time) for both and their ratio, three rounds.

Run: ``python scripts/grid_scan_speed.py [--seed 3]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
from trailblaze.policy.mapping.grid_scan import GridScanner
from trailblaze.policy.mapping.occupancy import OccupancyMap


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=3)
    args = parser.parse_args(argv)
    env = GridExploreEnv(GridEnvConfig())
    env.reset(seed=args.seed)
    w, g = env.world, env.world.grid
    origins = [np.array([g.origin[0] + (j + 0.5) * g.resolution,
                         g.origin[1] + (i + 0.5) * g.resolution])
               for i, j in np.argwhere(~w.occupied)[::3]]
    scanner = GridScanner(env.lidar)
    for _ in range(3):
        slow, fast = OccupancyMap(g, 6), OccupancyMap(g, 6)
        t = time.process_time()
        for o in origins:
            slow.integrate(env.lidar.scan(w.occupied, g, o))
        a = time.process_time() - t
        t = time.process_time()
        for o in origins:
            scanner.scan_into(fast, w.occupied, g, o)
        b = time.process_time() - t
        assert np.array_equal(slow._state, fast._state)
        n = len(origins)
        print(f"scan+integrate {a / n * 1e6:.1f} us  fused {b / n * 1e6:.1f} us  ratio {a / b:.2f}")


if __name__ == "__main__":
    main()
