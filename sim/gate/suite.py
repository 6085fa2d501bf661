"""Validation suites (``trailblaze validate``): the strictly validated YAML model and its loading.

A suite lists runs (a scenario, seeds, optional overrides) and the criteria every run must
meet before hardware (docs/VALIDATE.md). Errors are one ``InputError`` naming the suite file
and the field, like a scenario file's; ``trailblaze.sim.gate.validate`` runs and judges them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from pydantic import Field, ValidationError, model_validator

from trailblaze.resources import SUITES_DIR, shipped_scenarios, shipped_suites
from trailblaze.sim.batch.plan import parse_seeds
from trailblaze.sim.errors import InputError
from trailblaze.sim.go1.model import RobotMode
from trailblaze.sim.go1.stack import Controller
from trailblaze.sim.scenario.loading import _yaml, load_scenario, override
from trailblaze.sim.scenario.provenance import sha256_file
from trailblaze.sim.world.spec import StrictModel

_Count = Annotated[int, Field(ge=0)]
_Fraction = Annotated[float, Field(ge=0, le=1)]
_RESERVED = ("seed", "explorer")
"""Scenario fields a suite may not set: seeds come from ``seeds``, the explorer is the one
under validation (the command line's EXPLORER)."""


class Criteria(StrictModel):
    """What every run of the suite must meet; a criterion left out is not gated."""

    max_collisions_per_run: _Count | None = None
    """Collision events (any robot body touching an obstacle or wall) allowed in each run."""
    max_falls: _Count | None = None
    """Runs that end with status fell allowed in the whole suite (a run falls at most once)."""
    min_coverage: _Fraction | None = None
    """Final coverage every run must reach (each run, not a median: the worst seed counts)."""
    min_median_coverage: _Fraction | None = None
    """Median final coverage over a run entry's seeds (a softer, population-level demand)."""
    max_interventions_rate: _Fraction | None = None
    """Safety-filter interventions per decision allowed in each run."""
    max_move_timeouts_per_run: _Count | None = None
    """Waypoint moves the walker gave up on (robot stuck) allowed in each run."""
    max_error_runs: _Count = 0
    """Runs that failed to run (status error: nothing to judge) allowed in the suite."""
    max_stuck_runs: _Count | None = 0
    """Runs that ended stuck (no progress while a reachable frontier remained: pacing,
    standing still, circling) allowed in each run entry; null: not gated."""


CRITERIA: tuple[str, ...] = tuple(Criteria.model_fields)


class SuiteRun(StrictModel):
    """One line of a suite: a scenario at some seeds, with optional overrides."""

    scenario: Annotated[str, Field(min_length=1)]
    """A shipped scenario's name (``trailblaze scenarios``) or a path relative to the suite."""
    seeds: str | Annotated[int, Field(ge=0)]
    """``"A:B"`` (seeds A to B-1) or one seed N, as ``trailblaze sweep --seeds``."""
    name: Annotated[str, Field(min_length=1, max_length=100,
                               pattern=r"^[A-Za-z0-9_.-]+$")] | None = None
    """Label of the run in the report and its results folder; default the scenario's name
    (needed when one scenario appears twice)."""
    locomotion: RobotMode | None = None
    """Override the scenario's locomotion (legged / planar)."""
    max_decisions: Annotated[int, Field(ge=1, le=1_000_000)] | None = None
    """Override the scenario's decision budget."""
    controller: Controller | None = None
    """Override the legged locomotion stack (``robot.controller``: raibert / mpc); the report
    says which stack each run used and where the two disagree."""
    set_: dict[str, Any] = Field(default_factory=dict, alias="set")
    """Any other scenario field by its dotted path (as ``--set``); not seed or explorer.*."""
    criteria: Criteria | None = None
    """Criteria of this run that replace the suite's (the others still apply)."""


class SuiteModel(StrictModel):
    """A validation suite file."""

    name: Annotated[str, Field(min_length=1, max_length=100, pattern=r"^[A-Za-z0-9_.-]+$")]
    """Suite name (letters, digits, _ . -)."""
    description: str = ""
    """One line on what the suite covers (shown in the report)."""
    runs: Annotated[list[SuiteRun], Field(min_length=1)]
    """The runs; each scenario x seed is one physics run."""
    criteria: Criteria
    """The criteria every run must meet (a run's own ``criteria`` replace some)."""

    @model_validator(mode="after")
    def _gated(self) -> SuiteModel:
        if not self.criteria.model_fields_set - {"max_error_runs", "max_stuck_runs"}:
            raise ValueError("criteria: gate on at least one criterion; allowed: "
                             + ", ".join(CRITERIA))
        return self


@dataclass(frozen=True)
class Entry:
    """A suite run resolved: the scenario file, its seeds, overrides and effective criteria."""

    index: int
    label: str
    scenario_path: Path
    seeds: range
    overrides: dict[str, Any]
    criteria: Criteria


@dataclass(frozen=True)
class Suite:
    """A loaded suite: the model, its file and digest, the resolved runs."""

    model: SuiteModel
    path: Path
    sha256: str
    entries: tuple[Entry, ...]


def resolve_suite(arg: str | Path) -> Path:
    """An existing file as given, else a shipped suite of that name (``default``)."""
    p = Path(arg)
    if p.is_file():
        return p
    shipped = shipped_suites()
    if str(arg) in shipped:
        return shipped[str(arg)]
    raise InputError(f"no such file and no shipped suite of that name; shipped: "
                     f"{', '.join(shipped) or 'none'} (in {SUITES_DIR})", field="--suite")


def load_suite(arg: str | Path, explorer_fields: dict[str, Any]) -> Suite:
    """Read, validate and resolve a suite; every scenario and override is checked here, with
    the explorer under validation (``explorer_fields``: dotted scenario fields)."""
    path = resolve_suite(arg)
    file = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read: {err}", file=file) from None
    data = _yaml(text, file)
    if not isinstance(data, dict):
        raise InputError("must be a mapping with name, runs and criteria", file=file)
    try:
        model = SuiteModel.model_validate_json(json.dumps(data, default=str))
    except ValidationError as err:
        msg, field = _message(err)
        raise InputError(msg, file=file, field=field) from None
    entries = tuple(_entry(i, r, model.criteria, path, explorer_fields)
                    for i, r in enumerate(model.runs))
    labels = [e.label for e in entries]
    for i, label in enumerate(labels):
        if label in labels[:i]:
            raise InputError(f"two runs are labelled {label!r}; give one a name:",
                             file=file, field=f"runs[{i}].name")
    return Suite(model, path.resolve(), sha256_file(path), entries)


def _message(err: ValidationError) -> tuple[str, str | None]:
    """(message, field path) of the first pydantic error, with the allowed keys."""
    e = err.errors(include_url=False)[0]
    loc = ".".join(f"[{p}]" if isinstance(p, int) else str(p) for p in e["loc"]
                   if not (isinstance(p, str) and "[" in p)).replace(".[", "[")
    got = e.get("input")
    shown = json.dumps(got) if isinstance(got, str | int | float | bool | None) else ""
    if e["type"] == "extra_forbidden":
        parent = e["loc"][-2] if len(e["loc"]) > 1 else ""
        model = (Criteria if parent == "criteria" else SuiteRun if isinstance(parent, int)
                 else SuiteModel)
        names = [f.alias or k for k, f in model.model_fields.items()]
        return f"unknown key; allowed: {', '.join(names)}", loc
    msg = e["msg"].removeprefix("Value error, ")
    bounds = {"greater_than_equal": ">=", "greater_than": ">", "less_than_equal": "<=",
              "less_than": "<"}
    if "seeds" in e["loc"]:
        return f'must be "A:B" (seeds A to B-1) or one seed N >= 0, got {shown or "a list"}', (
            loc.removesuffix(".str").removesuffix(".int"))
    if e["type"] in bounds:
        limit = next(iter((e.get("ctx") or {"": "?"}).values()))
        return f"must be {bounds[e['type']]} {limit}, got {shown}", loc
    if e["type"] == "value_error" and ": " in msg:
        field, _, rest = msg.partition(": ")
        return rest, ".".join(p for p in (loc, field) if p)
    if e["type"] == "missing":
        return "required field is missing", loc
    return msg + (f", got {shown}" if shown else ""), loc or None


def _scenario_file(value: str, base: Path, file: str, field: str) -> Path:
    shipped = shipped_scenarios()
    if value in shipped:
        return shipped[value]
    p = (base / value) if not Path(value).is_absolute() else Path(value)
    if p.is_file():
        return p
    raise InputError(f"{value!r} is no file (relative to the suite) and no shipped scenario; "
                     f"shipped: {', '.join(shipped)}", file=file, field=field)


def _entry(i: int, run: SuiteRun, criteria: Criteria, path: Path,
           explorer_fields: dict[str, Any]) -> Entry:
    file, here = str(path), f"runs[{i}]"
    spath = _scenario_file(run.scenario, path.resolve().parent, file, f"{here}.scenario")
    try:
        seeds = parse_seeds(str(run.seeds))
    except InputError as err:
        raise InputError(str(err).split(": ", 1)[-1], file=file, field=f"{here}.seeds") from None
    for key in run.set_:
        if key.split(".")[0] in _RESERVED:
            raise InputError("a suite sets neither the seed (use seeds) nor the explorer "
                             "(the command line's EXPLORER)", file=file, field=f"{here}.set.{key}")
    changes: dict[str, tuple[Any, str]] = {k: (v, f"{here}.set.{k}") for k, v in run.set_.items()}
    if run.locomotion is not None:
        changes["locomotion"] = (run.locomotion, f"{here}.locomotion")
    if run.max_decisions is not None:
        changes["limits.max_decisions"] = (run.max_decisions, f"{here}.max_decisions")
    if run.controller is not None:
        changes["robot.controller"] = (run.controller, f"{here}.controller")
    try:
        s = load_scenario(spath)
    except InputError as err:
        raise InputError(f"{run.scenario}: {err}", file=file, field=f"{here}.scenario") from None
    overrides = {**explorer_fields, **{k: v for k, (v, _) in changes.items()}}
    for key, (value, where) in changes.items():  # one at a time, so the error names its field
        try:
            override(s, {key: value}, file="suite")
        except InputError as err:
            raise InputError(str(err).split(": ", 2)[-1], file=file, field=where) from None
    try:
        s = override(s, {**overrides, "seed": seeds[0]}, file="suite")
    except InputError as err:
        raise InputError(str(err).split(": ", 1)[-1], file=file, field=here) from None
    merged = criteria.model_copy(update=run.criteria.model_dump(exclude_unset=True)
                                 if run.criteria else {})
    return Entry(i, run.name or s.name, spath, seeds, overrides, merged)
