"""What an obstacle's material does to the LiDAR (``Arena.materials``; docs/WORLDS.md).

* matte: a return at any range up to the LiDAR's (the default of every obstacle).
* glass: no return at all. Glass geoms are in ``indoor.GLASS_GEOM_GROUP``, which the rays
  never test (``arena.py``), so nothing here: the beam goes on to whatever lies behind.
* dark: a return only up to ``range_m``; farther, no return (NaN: unknown, never free). And
  dropouts that come by surface, not by beam: each scan, each dark geom the beams hit drops
  every one of its returns with probability ``dropout`` (a dark wall vanishes from a scan as a
  whole, as low-reflectance surfaces do on 2-D LiDARs), from the LiDAR's own noise stream.

``SurfaceModel.apply`` is the hook ``MujocoLidar.scan`` calls on the ranges of a multiray scan
with the geom each beam hit (``MujocoLidar.geomid``).
"""

from __future__ import annotations

import mujoco
import numpy as np

from trailblaze.sim.world.spec import Dark


class SurfaceModel:
    """Per-geom LiDAR effects of the dark surfaces of a compiled model."""

    def __init__(self, dark_geoms: np.ndarray, ngeom: int, dark: Dark) -> None:
        self.is_dark = np.zeros(ngeom + 1, dtype=bool)  # index -1 (no hit) stays False
        self.is_dark[np.asarray(dark_geoms, dtype=np.int64)] = True
        self.range_m = float(dark.range_m)
        self.dropout = float(dark.dropout)

    @classmethod
    def of_arena(cls, arena, model: mujoco.MjModel) -> SurfaceModel | None:
        """The model of ``arena``'s dark boxes in ``model`` (None: no dark surface)."""
        names = [f"box_{k}" for k, m in enumerate(arena.materials) if m == "dark"]
        if not names:
            return None
        ids = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in names])
        return cls(ids, model.ngeom, arena.spec.indoor.dark)

    def apply(self, geomid: np.ndarray, ranges: np.ndarray, max_range: float,
              rng: np.random.Generator) -> np.ndarray:
        """``ranges`` with the dark surfaces' missing returns set to NaN."""
        dark = self.is_dark[geomid] & (ranges < max_range)
        if not dark.any():
            return ranges
        out = ranges.copy()
        out[dark & (ranges > self.range_m)] = np.nan
        if self.dropout:
            hit = np.unique(geomid[dark])
            gone = hit[rng.random(len(hit)) < self.dropout]
            out[dark & np.isin(geomid, gone)] = np.nan
        return out
