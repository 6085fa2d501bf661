"""A run's random streams by name (``RunStreams``) are the positional splits of the seed that
every recorded figure and pinned run was made with, so naming them moved no draw."""

from __future__ import annotations

import numpy as np
import pytest

from trailblaze.sim.episode.streams import PATHS, RunStreams
from trailblaze.sim.realism.randomize import OWN_STREAMS


def _split(seed: int, *path: int) -> np.random.Generator:
    """The old derivation written out: ``spawn(n)[k]`` down the path."""
    seq = np.random.SeedSequence(seed)
    for k in path:
        seq = seq.spawn(k + 1)[k]
    return np.random.default_rng(seq)


@pytest.mark.parametrize("seed", [0, 7, 2**40])
def test_each_named_stream_is_its_old_positional_split(seed: int) -> None:
    old = {"arena": (0,), "start": (1,), "explorer": (2,), "sensing": (3,), "terrain": (5, 0),
           "randomize": (5, 1), "push": (5, 2), "control": (5, 3), "tracking": (5, 8),
           "people": (9,), "lidar_dropout": (10,),
           **{f"field.{n}": (5, 4 + k + (k >= 4)) for k, n in enumerate(OWN_STREAMS)}}
    assert set(old) == set(PATHS)
    streams = RunStreams(seed)
    for name, path in old.items():
        assert streams.get(name).random(3).tolist() == _split(seed, *path).random(3).tolist()
    assert streams.get("explorer").random() == streams.get("explorer").random()  # fresh each
    assert streams.field("link_mass").random() == streams.get("field.link_mass").random()


def test_the_streams_differ_and_an_unknown_name_lists_the_known_ones() -> None:
    firsts = {RunStreams(3).get(n).random() for n in PATHS}
    assert len(firsts) == len(PATHS)
    with pytest.raises(KeyError, match="known: arena, start"):
        RunStreams(3).get("lidar")
