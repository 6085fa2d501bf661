"""Summary statistics shared by the grid-world evaluation and the physics sweeps."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np


def quartiles(values: Iterable[float]) -> dict[str, float | None]:
    """{"median", "q1", "q3"} of ``values`` by numpy's ``lower`` method: each figure is one of
    the values (a real episode's step count, a real run's coverage), never an interpolation
    between two. A figure that is not finite (it falls among infinite values), or every
    figure of an empty sample, is None."""
    v = np.asarray(list(values) if not isinstance(values, np.ndarray) else values, dtype=float)
    if not v.size:
        return {"median": None, "q1": None, "q3": None}
    q1, med, q3 = np.percentile(v, [25, 50, 75], method="lower")
    return {"median": _finite(med), "q1": _finite(q1), "q3": _finite(q3)}


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None
