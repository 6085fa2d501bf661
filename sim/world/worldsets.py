"""Sets of grid worlds from the physics side's arenas, for the grid-world evaluation
(``trailblaze eval --worlds``): generated floor plans by seed, or a folder of map files.

Both give ``policy.mapping.worlds.World`` ground truths, exactly what the physics arena of
the same spec rasterizes (``arena.kind: indoor`` / ``map``), so the grid world and a physics
run of the same building agree cell for cell.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from trailblaze.policy.mapping.worlds import World
from trailblaze.sim.world.arena import build_arena
from trailblaze.sim.world.spec import ArenaSpec


def indoor_worlds(rows: int, cols: int, resolution: float = 1.0) -> Callable[[int], World]:
    """Seed -> the floor plan ``arena.kind: indoor`` (default building fields) draws on a
    rows x cols grid of ``resolution`` m cells from ``default_rng(seed)``."""
    spec = ArenaSpec(kind="indoor", size_m=(cols * resolution, rows * resolution),
                     cell_size_m=resolution)

    def make(seed: int) -> World:
        return build_arena(spec, np.random.default_rng(seed)).world

    return make


def map_worlds(folder: Path, resolution: float = 1.0) -> tuple[Callable[[int], World], int]:
    """Seed -> the map file number (seed mod n) of ``folder``'s map_server YAMLs (sorted by
    name), at ``resolution`` m cells; and n. WorldError (field ``arena.map...``) for a broken
    map, FileNotFoundError when the folder holds none."""
    files = sorted(p for p in Path(folder).glob("*.y*ml") if p.suffix in (".yaml", ".yml"))
    if not files:
        raise FileNotFoundError(f"no map .yaml in {str(folder)!r}")
    worlds = [build_arena(ArenaSpec(kind="map", cell_size_m=resolution,
                                    map={"file": str(p.resolve())}), None).world  # type: ignore[arg-type]
              for p in files]
    return (lambda seed: worlds[seed % len(worlds)]), len(worlds)

