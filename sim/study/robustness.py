"""The robustness study (``trailblaze study robustness``): explorers x sensing conditions x seeds
as one resumable sweep, and its figures per condition and explorer (``DIR/study.json``).

A condition is a set of scenario field overrides (``robot.lidar.*``, ``robot.localization.*``).
Two axes, each a list of levels that starts at the ideal reference (exact LiDAR, ground-truth
pose: one set of runs shared by both axes):

* ``lidar``: range noise ``noise_std_m`` at each level, with beam dropout of half that figure
  per beam (``DROPOUT_PER_NOISE``: 0.02 m -> 1 %, 0.1 m -> 5 %);
* ``localization``: ``noisy`` with ``drift_m_per_m`` at each level (the pose noise stays at its
  0.02 m default), and ``odometry`` (dead reckoning, drifting without bound).

Every run is a sweep run (``sim/batch/sweep.py``) filed as
``DIR/runs/<scenario>.<condition>.<explorer>/<seed>.json``; the scenario's ``name`` is set to
that label too, so that the table and the summary keep the runs apart.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from trailblaze.policy.evaluation.stats import quartiles
from trailblaze.policy.explorers.names import EXPLORER_NAMES
from trailblaze.sim.episode.status import STATUSES
from trailblaze.sim.errors import InputError

if TYPE_CHECKING:
    from trailblaze.sim.batch.plan import RunSpec

AXES = ("lidar", "localization")
DEFAULT_EXPLORERS = ("sga", "sga-paper", "utility", "frontier", "mmpf")
DEFAULT_LIDAR_LEVELS = "0,0.02,0.05,0.1"
DEFAULT_LOCALIZATION_LEVELS = "0,0.01,0.03,0.1,odometry"
DROPOUT_PER_NOISE = 0.5
"""Beam dropout probability per metre of range noise std (0.02 m -> 0.01)."""
IDEAL = "ideal"
METRICS = ("coverage", "decisions", "collisions", "pose_error_m", "min_clearance_m",
           "false_free_cells", "interventions")
"""Per-run figures summarised as quartiles over seeds (``pose_error_m``: each run's median)."""


@dataclass(frozen=True)
class Condition:
    """One sensing condition: a label, where it sits on its axis, its scenario overrides."""

    key: str
    """File-safe name (``ideal``, ``lidar-0.05``, ``drift-0.03``, ``odometry``)."""
    level: str
    """The level as a table and a plot show it (``0.05``, ``odometry``, ``ground truth``)."""
    overrides: tuple[tuple[str, Any], ...] = ()


def _numbers(text: str, option: str, top: float, extra: str = "") -> list[float]:
    """Comma-separated levels in [0, top], each once (``extra``: the words also allowed)."""
    out: list[float] = []
    for part in text.split(","):
        try:
            x = float(part)
        except ValueError:
            x = math.nan
        if not (0.0 <= x <= top):
            raise InputError(f"levels are comma-separated numbers in [0, {top:g}], "
                             f"{extra}got {part.strip()!r}", field=option)
        if x not in out:
            out.append(x)
    return out


def lidar_axis(text: str) -> list[Condition]:
    """``--lidar-levels``: the ideal reference, then noise (and dropout) at each level > 0."""
    out = [Condition(IDEAL, "0")]
    for x in _numbers(text, "--lidar-levels", 1.0):
        if x > 0:
            out.append(Condition(f"lidar-{x:g}", f"{x:g}", (
                ("robot.lidar.noise_std_m", x),
                ("robot.lidar.dropout", round(DROPOUT_PER_NOISE * x, 6)))))
    return out


def localization_axis(text: str) -> list[Condition]:
    """``--localization-levels``: ground truth, then ``noisy`` at each drift, ``odometry``."""
    out = [Condition(IDEAL, "ground truth")]
    parts = [p.strip() for p in text.split(",")]
    drifts = [p for p in parts if p != "odometry"]
    levels = _numbers(",".join(drifts), "--localization-levels", 1.0,
                      "or odometry, ") if drifts else []
    for x in levels:
        out.append(Condition(f"drift-{x:g}", f"{x:g}", (
            ("robot.localization.mode", "noisy"), ("robot.localization.drift_m_per_m", x))))
    if "odometry" in parts:
        out.append(Condition("odometry", "odometry", (("robot.localization.mode", "odometry"),)))
    return out


def parse_explorers(text: str) -> list[str]:
    """``--explorers``: shipped explorer names, comma-separated."""
    names = [p.strip() for p in text.split(",") if p.strip()]
    bad = [n for n in names if n not in EXPLORER_NAMES]
    if bad or not names:
        raise InputError(f"unknown explorer {(bad or [text])[0]!r}; allowed: "
                         f"{', '.join(EXPLORER_NAMES)} (comma-separated)", field="--explorers")
    return list(dict.fromkeys(names))


def parse_axes(text: str) -> list[str]:
    """``--axes``: which axes to run."""
    names = [p.strip() for p in text.split(",") if p.strip()]
    bad = [n for n in names if n not in AXES]
    if bad or not names:
        raise InputError(f"unknown axis {(bad or [text])[0]!r}; allowed: {', '.join(AXES)}",
                         field="--axes")
    return list(dict.fromkeys(names))


@dataclass(frozen=True)
class Study:
    """What a study runs: its axes' conditions, explorers, seeds, on one scenario."""

    scenario_path: str
    scenario: str
    axes: dict[str, list[Condition]]
    explorers: list[str]
    seeds: list[int]
    changes: dict[str, Any]
    """Overrides of every run (``--locomotion``, ``--set``...), before the condition's."""

    def conditions(self) -> list[Condition]:
        """Every condition once, in axis order."""
        seen: dict[str, Condition] = {}
        for conds in self.axes.values():
            for c in conds:
                seen.setdefault(c.key, c)
        return list(seen.values())

    def label(self, cond: Condition, explorer: str) -> str:
        return f"{self.scenario}.{cond.key}.{explorer}"

    def specs(self, out_dir: str | Path) -> list[RunSpec]:
        """Every condition x explorer x seed as a sweep spec (validated here: InputError),
        seed by seed: a study stopped early holds every condition at its first seeds."""
        from trailblaze.sim.batch.plan import plan  # MuJoCo and torch: not for the CLI's parser

        per_cell: list[list[RunSpec]] = []
        for cond in self.conditions():
            for e in self.explorers:
                label = self.label(cond, e)
                ov = {**self.changes, **dict(cond.overrides), "explorer.name": e,
                      "explorer.checkpoint": None, "name": label}
                per_cell.append([replace(sp, name=label)
                                 for sp in plan([self.scenario_path], self.seeds, ov, out_dir)])
        return [cell[i] for i in range(len(self.seeds)) for cell in per_cell]


def _stored(out: Path, spec: RunSpec) -> dict[str, Any] | None:
    """The finished result of ``spec`` in ``out`` (None: missing, stale or interrupted)."""
    from trailblaze.sim.batch.results import result_path

    try:
        s = json.loads(result_path(out, spec.name, spec.seed).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if s.get("sweep") != spec.identity() or s.get("status") in ("interrupted", None):
        return None
    return s


def _value(run: dict[str, Any], metric: str) -> float | None:
    v = run.get(metric)
    if metric == "pose_error_m":
        v = v.get("median") if isinstance(v, dict) else None
    return None if v is None or not math.isfinite(float(v)) else float(v)


def cell(runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One condition x explorer: statuses, falls, and quartiles over seeds of ``METRICS``
    (runs that errored count in ``status`` only)."""
    done = [r for r in runs if r.get("status") != "error"]
    return {
        "runs": len(runs),
        "seeds": sorted(int(r["seed"]) for r in runs),
        "status": {s: sum(r.get("status") == s for r in runs) for s in STATUSES},
        "falls": sum(r.get("status") == "fell" for r in runs),
        "collision_events": sum(int(r.get("collisions") or 0) for r in done),
        **{m: quartiles([v for r in done if (v := _value(r, m)) is not None]) for m in METRICS},
    }


def collect(study: Study, specs: Sequence[RunSpec], out_dir: str | Path, *, command: str,
            wall_time_s: float, interrupted: bool, load: Sequence[float],
            reused: int = 0) -> dict[str, Any]:
    """``study.json``: the plan, the machine, and per condition x explorer the figures."""
    out = Path(out_dir)
    runs: dict[str, list[dict[str, Any]]] = {}
    for sp in specs:
        s = _stored(out, sp)
        if s is not None:
            runs.setdefault(sp.name, []).append(s)
    table = {c.key: {e: cell(runs.get(study.label(c, e), [])) for e in study.explorers}
             for c in study.conditions()}
    found = sum(len(v) for v in runs.values())
    return {
        "study": "robustness",
        "command": command,
        "scenario": study.scenario,
        "changes": study.changes,
        "seeds": study.seeds,
        "explorers": study.explorers,
        "dropout_per_noise_m": DROPOUT_PER_NOISE,
        "axes": {a: [{"condition": c.key, "level": c.level, "overrides": dict(c.overrides)}
                     for c in conds] for a, conds in study.axes.items()},
        "conditions": table,
        "runs": len(specs),
        "runs_with_results": found,
        "complete": found == len(specs) and not interrupted,
        "wall_time_s": round(wall_time_s, 1),
        "reused": reused,
        "machine": {"cpus": os.cpu_count(), "load_avg_1_5_15": [round(x, 2) for x in load]},
    }


def write_study(data: dict[str, Any], out_dir: str | Path) -> Path:
    from trailblaze.sim.batch.results import write_json_atomic

    path = Path(out_dir) / "study.json"
    write_json_atomic(path, data)
    return path
