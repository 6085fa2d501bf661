"""scripts/tour_variants.py: the screened tour variants are real explorers that finish."""

from __future__ import annotations

import numpy as np
import pytest

from scripts.tour_variants import OptimisticTour, SwitchExplorer
from tests.policy.explorers.test_tour_oracle import _env, _first, _run, _small_connected_world
from trailblaze.policy.explorers.tour import TourExplorer


@pytest.mark.parametrize("make", [lambda: TourExplorer(first_gain=0.3),
                                  lambda: SwitchExplorer(known=0.5), OptimisticTour])
def test_each_variant_explores_a_small_world_fully(make) -> None:
    cov = _run(make(), 2)
    assert _first(cov, 0.95) < 300


def test_first_gain_prices_the_first_leg_by_the_gain() -> None:
    env = _env()
    env.reset(seed=3, options={"world": _small_connected_world(3)})
    plain = TourExplorer(gain="disc", standoff=0, lam=0.15)
    greedy = TourExplorer(first_gain=5.0, gain="disc", standoff=0, lam=0.15)
    for ex in (plain, greedy):
        ex.reset(np.random.default_rng(0))
    view = env.view()
    plain.plan(view)
    greedy.plan(view)
    # at 5 moves per unit of gain the first leg goes to the most informative viewpoint
    assert greedy.gains[0] == max(greedy.gains + plain.gains)
    with pytest.raises(ValueError):
        TourExplorer(first_gain=-1)
