"""Time of one ``Planner.plan`` on a robot-sized map (docs/DEPLOY.md): a 20 x 20 m ROS grid at
5 cm (400 x 400 cells) with a walled 16 x 16 m free room and 25 pillars of 0.2-0.6 m radius,
``utility`` at 1 m cells, the default body checks (obstacle points from the occupied cells),
10 decisions walking the waypoints; prints the median and the largest time, milliseconds.

    python -m scripts.planner_latency
"""

from __future__ import annotations

import time

import numpy as np

from trailblaze.deploy import Planner


def main() -> None:
    res, n = 0.05, 400
    g = np.full((n, n), -1, np.int8)
    yy, xx = np.mgrid[0:n, 0:n] * res + res / 2
    g[(xx > 2) & (xx < 18) & (yy > 2) & (yy < 18)] = 0
    rng = np.random.default_rng(0)
    for cx, cy, r in rng.uniform([3, 3, 0.2], [17, 17, 0.6], (25, 3)):
        g[(xx - cx) ** 2 + (yy - cy) ** 2 < r * r] = 100
    g[((xx > 1.9) & (xx < 2.1)) | ((yy > 1.9) & (yy < 2.1))] = 100
    p = Planner("utility")
    p.reset(0)
    pose, times = (10.5, 10.5), []
    for _ in range(10):
        t = time.perf_counter()
        wp = p.plan(g, res, (0.0, 0.0), pose)
        times.append(1000 * (time.perf_counter() - t))
        pose = (wp.x_m, wp.y_m)
    print(f"occupied cells {int((g == 100).sum())}; plan: median {np.median(times):.0f} ms, "
          f"max {max(times):.0f} ms (the first includes compiling the map kernels)")


if __name__ == "__main__":
    main()
