"""Variants of the tour planner screened on TRAINING worlds (``tour``'s own options, its
ray-cast gain and next-best-view standoff among them, through ``--variant tour --param``).

    python -m scripts.tour_variants --variant first_leg --param first_gain=0.15 --worlds 0:20
    python -m scripts.tour_variants --variant switch --param known=0.6 --worlds 0:20
    python -m scripts.tour_variants --variant optimistic --worlds 0:10
    python -m scripts.tour_variants --variant tour --worlds 0:20      # the baselines, as
    python -m scripts.tour_variants --variant utility --worlds 0:20   # shipped
    python -m scripts.tour_variants --variant tour --param gain=disc --param standoff=0 \
        --param lam=0.15 --worlds 0:20                                # the first tour
    python -m scripts.tour_variants --variant tour --param standoff=3 --worlds 0:20

Each episode of the nominal grid world (seed e: world e) runs until 95 % coverage or 1,000
steps; printed: median and mean steps to 95 % and the medians to 90 and 80 %.

* ``first_leg``: the first ``tour`` (``FIRST_TOUR``) with the first leg of the open path
  priced d - first_gain * g (the TSP then minimises the path length less first_gain x the
  first viewpoint's gain: a utility-style first choice with the tour as look-ahead). Path
  lengths in tenths of a move.
* ``switch``: ``utility`` until the known fraction of the map reaches ``known``, then
  the first ``tour`` (utility is faster to 80 %, that tour from 80 to 95 %).
* ``optimistic``: a coverage tour on the optimistic map (unknown cells passable): viewpoints
  by greedy cover of the unknown cells that can still be seen (unknown regions touching a
  free cell) with discs of ``radius`` cells, never within ``avoid`` cells of a visited cell;
  the ``tsp_nodes`` nearest in an OR-Tools open path; re-planned when the target is reached,
  blocked, shows less than half ``min_gain`` or after ``replan`` decisions; the first
  ``tour`` where no move leads on.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp

import numpy as np
from scipy import ndimage

from trailblaze.policy.explorers.base import AgentView, Explorer
from trailblaze.policy.explorers.classical import bfs_distance, descend
from trailblaze.policy.explorers.tour import TourExplorer
from trailblaze.policy.explorers.tsp import open_path
from trailblaze.policy.explorers.utility import UtilityFrontierExplorer
from trailblaze.policy.mapping.gain import unknown_within
from trailblaze.policy.mapping.grid import FREE, OCCUPIED, UNKNOWN

FIRST_TOUR = {"gain": "disc", "standoff": 0, "lam": 0.15}
"""The tour planner the first three variants were screened against (viewpoints on frontier
cells, disc gain); ``--variant tour --param gain=disc --param standoff=0 --param lam=0.15``
runs it."""


class SwitchExplorer(Explorer):
    name = "switch"

    def __init__(self, known: float = 0.7) -> None:
        self.known = float(known)
        self.u, self.t = UtilityFrontierExplorer(), TourExplorer(**FIRST_TOUR)
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        self.u.reset(rng)
        self.t.reset(rng)
        self.on = False

    def act(self, view: AgentView) -> int:
        if not self.on:
            st = view.map.state
            self.on = np.count_nonzero(st != UNKNOWN) / st.size >= self.known
        return (self.t if self.on else self.u).act(view)


class OptimisticTour(Explorer):
    name = "optimistic"

    def __init__(self, radius: float = 4.5, min_gain: int = 8, replan: int = 8,
                 max_views: int = 60, tsp_nodes: int = 20, avoid: int = 2) -> None:
        self.radius, self.min_gain, self.replan = float(radius), int(min_gain), int(replan)
        self.max_views, self.tsp_nodes, self.avoid = int(max_views), int(tsp_nodes), int(avoid)
        self.fallback = TourExplorer(**FIRST_TOUR)
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        self.target: tuple[int, int] | None = None
        self.age = 0
        self.fallback.reset(rng)

    def _plan(self, view: AgentView, passable: np.ndarray, todo: np.ndarray):
        start = np.zeros_like(passable)
        start[view.cell] = True
        d0 = bfs_distance(passable, start)
        ok = (d0 >= 0) & ~ndimage.binary_dilation(view.visits > 0, iterations=self.avoid)
        left = todo.copy()
        ii, jj = np.ogrid[: left.shape[0], : left.shape[1]]
        views = []
        for _ in range(self.max_views):
            g = np.where(ok, unknown_within(left, self.radius), -1)
            k = int(np.argmax(g))
            if g.ravel()[k] < self.min_gain:
                break
            c = divmod(k, left.shape[1])
            views.append(c)
            left &= (ii - c[0]) ** 2 + (jj - c[1]) ** 2 > self.radius ** 2
        if not views:
            return None
        views = [views[k] for k in np.argsort([d0[v] for v in views],
                                              kind="stable")[: self.tsp_nodes]]
        n = len(views)
        dist = np.zeros((n + 1, n + 1), dtype=np.int64)
        dist[0, 1:] = [d0[v] for v in views]
        for a in range(n):
            m = np.zeros_like(passable)
            m[views[a]] = True
            da = bfs_distance(passable, m)
            dist[a + 1, 1:] = [da[v] for v in views]
        dist[1:, 0] = 0
        order = open_path(dist) or [1]
        return views[order[0] - 1]

    def act(self, view: AgentView) -> int:
        ctx = view.context
        raw = view.map.state
        lab, n = ndimage.label(raw == UNKNOWN)
        touch = ndimage.binary_dilation(raw == FREE, structure=np.ones((3, 3), bool))
        keep = np.zeros(n + 1, bool)
        keep[np.unique(lab[touch & (lab > 0)])] = True
        keep[0] = False
        todo = keep[lab]  # unknown cells of regions a scan can still open
        passable = ctx.state != OCCUPIED
        passable[view.cell] = True
        self.age += 1
        t = self.target
        if (t is None or t == view.cell or not passable[t] or self.age >= self.replan
                or unknown_within(todo, self.radius)[t] < self.min_gain / 2):
            self.age = 0
            t = self.target = self._plan(view, passable, todo)
        if t is None:
            return self.fallback.act(view)
        m = np.zeros_like(passable)
        m[t] = True
        a = descend(bfs_distance(passable, m, view.cell), view.cell, ctx.feasible)
        return self.fallback.act(view) if a is None else a


def _make(variant: str, params: dict) -> Explorer:
    if variant == "utility":
        return UtilityFrontierExplorer(**params)
    if variant == "first_leg":
        return TourExplorer(**{**FIRST_TOUR, **params})
    if variant == "tour":
        return TourExplorer(**params)
    if variant == "switch":
        return SwitchExplorer(**params)
    return OptimisticTour(**params)


def steps(job: tuple[str, dict, int, int]) -> list[int]:
    """Steps to 80, 90, 95 % on world ``seed`` (10**4: never within 1,000)."""
    from trailblaze.policy.gridworld.env import GridEnvConfig, GridExploreEnv
    from trailblaze.policy.mapping.worlds import WorldConfig

    variant, params, seed, circles = job
    env = GridExploreEnv(GridEnvConfig(world=WorldConfig(circles=circles),
                                       terminate_on_coverage=False, max_steps=1000))
    env.reset(seed=seed)
    ex = _make(variant, params)
    ex.reset(np.random.default_rng([seed, 7]))
    got = [10**4] * 3
    for t in range(1000):
        _, _, _, _, info = env.step(ex.act(env.view()))
        for k, lv in enumerate((0.8, 0.9, 0.95)):
            if got[k] == 10**4 and info["coverage"] >= lv:
                got[k] = t + 1
        if got[-1] < 10**4:
            break
    return got


def _value(text: str) -> float | str:
    """A --param value: a number where it reads as one (``prize=0.3``), else the word
    (``gain=rays``)."""
    try:
        return float(text)
    except ValueError:
        return text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--variant", required=True,
                   choices=("first_leg", "switch", "optimistic", "tour", "utility"))
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE")
    p.add_argument("--worlds", default="0:20", help="training seeds FIRST:END (< 1000)")
    p.add_argument("--obstacles", type=int, default=45, help="circles per world")
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args(argv)
    params = {k: _value(v) for k, _, v in (s.partition("=") for s in a.param)}
    first, _, end = a.worlds.partition(":")
    seeds = list(range(int(first), int(end)))
    if any(s >= 1000 for s in seeds):
        p.error("--worlds: training seeds only (< 1000)")
    jobs = [(a.variant, params, s, a.obstacles) for s in seeds]
    if a.workers > 1:
        with mp.get_context("fork").Pool(a.workers) as pool:
            res = np.array(pool.map(steps, jobs), dtype=float)
    else:
        res = np.array([steps(j) for j in jobs], dtype=float)
    print(f"{a.variant} {params} worlds {a.worlds}: steps to 95 % median "
          f"{np.median(res[:, 2]):.1f} mean {res[:, 2].mean():.1f}; to 90 % "
          f"{np.median(res[:, 1]):.1f}; to 80 % {np.median(res[:, 0]):.1f}")
    print("per world:", res[:, 2].astype(int).tolist())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
