"""LiveMap: a person's hits fade once beams pass where the person stood (hit / miss log-odds),
a wall's stay; without ``clear_dynamic`` nothing fades (the plain map's behaviour)."""

from __future__ import annotations

import numpy as np

from trailblaze.policy.mapping.dynamic import LOG_ODDS_HIT, LiveMap
from trailblaze.policy.mapping.grid import GridSpec
from trailblaze.policy.mapping.occupancy import OccupancyMap, Scan

GRID = GridSpec(20, 20, 0.5, (0.0, 0.0))
ANGLES = np.linspace(-np.pi, np.pi, 720, endpoint=False)
ORIGIN = np.array([2.25, 5.25])
WALL_X = 8.0  # a wall across the grid at x = 8 m (the cells from column 16 on)


def _ranges(person: bool) -> np.ndarray:
    """Ranges from ORIGIN to the wall, and to a 0.2 m person at (4.75, 5.25) if present."""
    c, s = np.cos(ANGLES), np.sin(ANGLES)
    r = np.where(c > 1e-9, (WALL_X - ORIGIN[0]) / np.where(c > 1e-9, c, 1.0), 9.0)
    if person:
        px, py, rad = 4.75 - ORIGIN[0], 5.25 - ORIGIN[1], 0.2
        b = px * c + py * s
        disc = b * b - (px * px + py * py - rad * rad)
        hit = (disc > 0) & (b > 0)
        r = np.where(hit, np.minimum(r, b - np.sqrt(np.maximum(disc, 0))), r)
    return np.minimum(r, 6.0)


def _scan(person: bool) -> Scan:
    return Scan(ORIGIN, ANGLES, _ranges(person), 6.0)


def _blocked_near_person(m: OccupancyMap) -> bool:
    return bool(m.blocked[9:12, 8:11].any())


def test_person_fades_wall_stays() -> None:
    live = LiveMap(GRID, 6.0, clearance=(0.45, 0.22), clear_dynamic=True)
    plain = OccupancyMap(GRID, 6.0, clearance=(0.45, 0.22))
    for m in (live, plain):
        m.integrate(_scan(person=True))
        assert _blocked_near_person(m)
    for _ in range(4):  # the person walked away: the beams pass where it stood
        for m in (live, plain):
            m.integrate(_scan(person=False))
    assert not _blocked_near_person(live) and _blocked_near_person(plain)
    assert live.cleared_points > 0
    pts = live.hit_points()
    assert not np.any(np.hypot(pts[:, 0] - 4.75, pts[:, 1] - 5.25) < 0.3)
    # the wall's hits stay: the blocks are those of a map that never saw the person
    wall = OccupancyMap(GRID, 6.0, clearance=(0.45, 0.22))
    wall.integrate(_scan(person=False))
    assert np.array_equal(live.blocked, wall.blocked)
    assert np.array_equal(live.east_blocked, wall.east_blocked)
    assert live.log_odds[10, 16] >= 4 * LOG_ODDS_HIT - 1e-5  # the wall: hit in each unhidden scan
    assert live.log_odds[10, 9] < 0  # where the person stood


def test_one_scan_through_does_not_clear() -> None:
    live = LiveMap(GRID, 6.0, clearance=(0.45, 0.22), clear_dynamic=True)
    live.integrate(_scan(person=True))
    live.integrate(_scan(person=True))
    live.integrate(_scan(person=False))  # one look through: the person may be back
    assert _blocked_near_person(live)


def test_off_is_the_plain_map() -> None:
    live = LiveMap(GRID, 6.0, clearance=(0.45, 0.22))
    plain = OccupancyMap(GRID, 6.0, clearance=(0.45, 0.22))
    for person in (True, False, False, False):
        live.integrate(_scan(person))
        plain.integrate(_scan(person))
    assert np.array_equal(live.state, plain.state)
    assert np.array_equal(live.blocked, plain.blocked)
    assert np.array_equal(live.hit_points(), plain.hit_points())
