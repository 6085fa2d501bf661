"""The random streams of a run, each derived from the scenario's seed by name.

A stream is a child of ``numpy.random.SeedSequence(seed)`` fixed by its path of child
indices (``SeedSequence(seed).spawn(n)[k]`` is the child with spawn key ``(k,)`` for every
``n > k``, so adding a stream never moves another). The paths are the ones the runs have
always used, so every figure, recording and pinned run is unchanged:

==============================  ==========  =================================================
name                            path        draws
==============================  ==========  =================================================
``arena``                       0           obstacles, map and building layouts
``start``                       1           a random start cell
``explorer``                    2           the explorer's own randomness (``reset(rng)``)
``sensing``                     3           LiDAR noise and the pose estimator's
``terrain``                     5, 0        terrain heights
``randomize``                   5, 1        domain randomization of the body
``push``                        5, 2        random pushes
``control``                     5, 3        control noise (``robot.control``)
``field.NAME``                  5, 4 + k    randomization field ``OWN_STREAMS[k]`` (k >= 4: 5 + k)
``tracking``                    5, 8        velocity tracking noise
``people``                      9           the walking people
``lidar_dropout``               10          the LiDAR's clustered dropout
==============================  ==========  =================================================

Child 4, children 6 to 8 and the realism stream's children past the last field's are free.
"""

from __future__ import annotations

import numpy as np

from trailblaze.sim.realism.randomize import OWN_STREAMS

REALISM = 5
"""The first index of every hardware-realism stream's path."""
TRACKING = 8
"""The tracking stream's child of the realism stream: after the first four fields' own; the
fields added later come after it."""

PATHS: dict[str, tuple[int, ...]] = {
    "arena": (0,), "start": (1,), "explorer": (2,), "sensing": (3,),
    "terrain": (REALISM, 0), "randomize": (REALISM, 1), "push": (REALISM, 2),
    "control": (REALISM, 3),
    **{f"field.{name}": (REALISM, 4 + k + (4 + k >= TRACKING))
       for k, name in enumerate(OWN_STREAMS)},
    "tracking": (REALISM, TRACKING),
    "people": (9,),
    "lidar_dropout": (10,),
}
"""Every stream of a run by name: its path of child indices under the seed."""


class RunStreams:
    """The random streams of the run of ``seed``, by name (``PATHS``).

    ``get(name)`` returns a new generator at the start of the stream each call, so two calls
    give the same draws and no part of the run can shift another's by drawing more or less.
    """

    def __init__(self, seed: int) -> None:
        self.seed = int(seed)

    def sequence(self, name: str) -> np.random.SeedSequence:
        """The ``SeedSequence`` of stream ``name`` (a KeyError names the known ones)."""
        try:
            path = PATHS[name]
        except KeyError:
            raise KeyError(f"no random stream {name!r}; known: {', '.join(PATHS)}") from None
        return np.random.SeedSequence(self.seed, spawn_key=path)

    def get(self, name: str) -> np.random.Generator:
        """A fresh generator of stream ``name``."""
        return np.random.default_rng(self.sequence(name))

    def field(self, name: str) -> np.random.Generator:
        """The generator of randomization field ``name`` (one of ``OWN_STREAMS``)."""
        return self.get(f"field.{name}")
