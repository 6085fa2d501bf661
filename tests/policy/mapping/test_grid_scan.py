"""The fused grid scan leaves the map exactly as ``GridLidar.scan`` + ``integrate`` would."""

from __future__ import annotations

import numpy as np
import pytest

from trailblaze.policy.mapping.grid import FREE, OCCUPIED
from trailblaze.policy.mapping.grid_lidar import GridLidar
from trailblaze.policy.mapping.grid_scan import GridScanner
from trailblaze.policy.mapping.occupancy import OccupancyMap
from trailblaze.policy.mapping.worlds import WorldConfig, generate_world


@pytest.mark.parametrize(("max_range", "beams"), [(5.0, 360), (3.0, 90), (30.0, 360)])
def test_same_map_as_scan_then_integrate(max_range: float, beams: int) -> None:
    world = generate_world(np.random.default_rng(7), WorldConfig())
    g = world.grid
    lidar = GridLidar(max_range, beams)
    scanner = GridScanner(GridLidar(max_range, beams))
    slow, fast = OccupancyMap(g, max_range + 1), OccupancyMap(g, max_range + 1)
    cells = np.argwhere(~world.occupied)
    pick = np.random.default_rng(0).choice(len(cells), 60, replace=False)
    # Border cells too, where the reach leaves the map.
    for i, j in [*cells[pick], *cells[(cells == 0).any(axis=1)][:10]]:
        o = np.array([g.origin[0] + (j + 0.5) * g.resolution,
                      g.origin[1] + (i + 0.5) * g.resolution])
        n_slow = slow.integrate(lidar.scan(world.occupied, g, o))
        n_fast = scanner.scan_into(fast, world.occupied, g, o)
        assert n_fast == n_slow
        assert slow.dirty == fast.dirty
        assert np.array_equal(slow._state, fast._state)
        assert np.array_equal(slow._free, fast._free) and np.array_equal(slow._hit, fast._hit)
    assert np.count_nonzero(fast.state == FREE) > 100  # the scans saw free space
    assert np.count_nonzero(fast.state == OCCUPIED) > 20  # and obstacles
