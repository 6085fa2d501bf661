"""The ray-cast information gain: what a scan from a cell would see on the current map."""

from __future__ import annotations

import numpy as np

from trailblaze.policy.mapping.gain import unknown_within, visible_unknown
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN


def test_on_an_unknown_map_it_is_the_disc_less_the_cell_itself() -> None:
    st = np.full((30, 30), UNKNOWN, dtype=np.int8)
    cells = np.array([[15, 15], [10, 12]])
    disc = unknown_within(st == UNKNOWN, 5.0)
    assert visible_unknown(st, cells, 5.0).tolist() == [disc[15, 15] - 1, disc[10, 12] - 1]


def test_the_border_and_known_cells_bound_it() -> None:
    st = np.full((30, 30), UNKNOWN, dtype=np.int8)
    corner, inside = visible_unknown(st, np.array([[0, 0], [15, 15]]), 5.0)
    assert corner < inside / 3  # a quarter disc: the border is a wall
    st[10:21, 10:21] = FREE
    assert visible_unknown(st, np.array([[15, 15]]), 5.0)[0] == 0  # all in range is known


def test_an_occupied_wall_hides_the_cells_behind_it_and_its_inside() -> None:
    st = np.full((30, 30), UNKNOWN, dtype=np.int8)
    st[:, 15:] = FREE
    st[:, 14] = OCCUPIED  # a known wall west of the agent, unknown behind it
    assert visible_unknown(st, np.array([[15, 17]]), 5.0)[0] == 0
    assert unknown_within(st == UNKNOWN, 5.0)[15, 17] > 0  # the disc gain counts them
    st[:, 14] = UNKNOWN  # the wall unseen: the cells behind it count, as if it were free
    assert visible_unknown(st, np.array([[15, 17]]), 5.0)[0] > 10


def test_a_box_of_obstacle_shades_part_of_the_disc() -> None:
    st = np.full((30, 30), UNKNOWN, dtype=np.int8)
    st[15, 17] = OCCUPIED
    shaded, open_ = visible_unknown(st, np.array([[15, 15], [5, 5]]), 5.0)
    assert 3 <= open_ - shaded <= 20  # the cell itself and the cells straight behind it
