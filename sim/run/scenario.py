"""Typed, strictly validated scenario files: one YAML file describes one physics experiment.

Every field has a default except ``name``; unknown keys, wrong types and out-of-range values
are rejected with one line naming the file, the field path and the allowed values
(``trailblaze.sim.errors.InputError``). ``trailblaze run --schema`` prints the JSON schema.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from trailblaze.sim.errors import InputError

EXPLORER_NAMES = ("sga", "sga-paper", "frontier", "random")
LOCOMOTION_MODES = ("legged", "planar")

MAX_CELLS = 1_000_000
"""Largest grid (rows x cols) a scenario may ask for; beyond it maps would not fit in memory."""
MAX_RANGE_CELLS = 200
"""Largest LiDAR range in cells; a scan touches (2 x range)^2 cells."""
PosFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]


class _Model(BaseModel):
    """Strict, frozen, no unknown keys, no NaN / infinity."""

    model_config = ConfigDict(
        extra="forbid", strict=True, frozen=True, allow_inf_nan=False, use_attribute_docstrings=True
    )


def _range(lo: float, hi: float, what: str) -> None:
    if lo > hi:
        raise ValueError(f"{what}: need min <= max, got [{lo}, {hi}]")


class CylinderField(_Model):
    """Randomly placed vertical cylinders (the paper's circular obstacles)."""

    count: Annotated[int, Field(ge=0, le=10000)] = 0
    """Number of cylinders; centres uniform over the arena, overlaps allowed."""
    radius_m: tuple[PosFloat, PosFloat] = (1.0, 3.0)
    """Radius range [min, max], metres, drawn uniformly."""
    height_m: PosFloat = 1.0
    """Cylinder height, metres (must exceed the LiDAR mount height to be seen)."""
    snap_to_cells: bool = False
    """Centre each cylinder on a distinct, uniformly drawn cell (no cell shared with a snapped
    box); the radius must then be <= cell_size_m / 2."""

    @model_validator(mode="after")
    def _check(self) -> CylinderField:
        _range(*self.radius_m, "radius_m")
        return self


class BoxField(_Model):
    """Randomly placed axis-aligned boxes (the lab's LEGO blocks)."""

    count: Annotated[int, Field(ge=0, le=10000)] = 0
    """Number of boxes; centres uniform over the arena, overlaps allowed."""
    half_extent_m: tuple[PosFloat, PosFloat] = (0.25, 0.5)
    """Half-extent range [min, max] per horizontal axis, metres, drawn uniformly."""
    height_m: PosFloat = 0.5
    """Box height, metres."""
    snap_to_cells: bool = False
    """Centre each box on a distinct, uniformly drawn cell (blocks laid out on the lab's grid,
    so free cell centres keep their clearance); half extents must then be <= cell_size_m / 2."""

    @model_validator(mode="after")
    def _check(self) -> BoxField:
        _range(*self.half_extent_m, "half_extent_m")
        return self


class ExplicitObstacle(_Model):
    """One obstacle at a fixed place: a cylinder (radius_m) or an axis-aligned box."""

    shape: Literal["cylinder", "box"]
    """Obstacle kind."""
    center_m: tuple[float, float]
    """World (x, y) of the centre, metres; the arena spans [0, width] x [0, height]."""
    radius_m: PosFloat | None = None
    """Cylinder radius, metres (cylinders only)."""
    half_extent_m: tuple[PosFloat, PosFloat] | None = None
    """Box half extents (hx, hy), metres (boxes only). Heights: cylinders.height_m /
    boxes.height_m."""

    @model_validator(mode="after")
    def _check(self) -> ExplicitObstacle:
        if self.shape == "cylinder" and (self.radius_m is None or self.half_extent_m is not None):
            raise ValueError("a cylinder needs radius_m and no half_extent_m")
        if self.shape == "box" and (self.half_extent_m is None or self.radius_m is not None):
            raise ValueError("a box needs half_extent_m and no radius_m")
        return self

    def inside(self, size: tuple[float, float]) -> bool:
        """True when the centre lies in the [0, w] x [0, h] arena footprint."""
        return 0 <= self.center_m[0] <= size[0] and 0 <= self.center_m[1] <= size[1]


class Obstacles(_Model):
    """Obstacles of the arena: random cylinders, random boxes and an explicit list, combined."""

    cylinders: CylinderField = CylinderField()
    """Random cylinders."""
    boxes: BoxField = BoxField()
    """Random boxes."""
    explicit: tuple[ExplicitObstacle, ...] = ()
    """Obstacles at fixed places."""


class Walls(_Model):
    """Boundary walls around the arena (outside its [0, w] x [0, h] footprint)."""

    enabled: bool = True
    """Build the four boundary walls."""
    height_m: PosFloat = 1.0
    """Wall height, metres."""
    thickness_m: PosFloat = 0.2
    """Wall thickness, metres."""


class Arena(_Model):
    """The arena: a w x h metre rectangle with its corner at the world origin, cut into cells."""

    size_m: tuple[PosFloat, PosFloat] = (8.0, 8.0)
    """[width along x, height along y], metres; each a whole number of cells."""
    cell_size_m: Annotated[float, Field(gt=0, le=10)] = 1.0
    """Grid resolution r_g, metres."""
    obstacles: Obstacles = Obstacles()
    """Obstacles."""
    walls: Walls = Walls()
    """Boundary walls."""
    min_free_fraction: Annotated[float, Field(gt=0, le=1)] = 0.2
    """Random draws whose largest connected free region is below this share are redrawn."""

    @model_validator(mode="after")
    def _check(self) -> Arena:
        for axis, v in zip(("width", "height"), self.size_m, strict=True):
            n = v / self.cell_size_m
            if abs(n - round(n)) > 1e-6 or round(n) < 1:
                raise ValueError(
                    f"size_m: {axis} {v} m is not a whole number of {self.cell_size_m} m cells"
                )
        if self.shape[0] * self.shape[1] > MAX_CELLS:
            raise ValueError(f"size_m: {self.shape[0]} x {self.shape[1]} cells; at most "
                             f"{MAX_CELLS} cells (memory)")
        cy, bx = self.obstacles.cylinders, self.obstacles.boxes
        for what, field, snap, top in (("cylinders", "radius_m", cy.snap_to_cells, cy.radius_m[1]),
                                       ("boxes", "half_extent_m", bx.snap_to_cells,
                                        bx.half_extent_m[1])):
            if snap and top > self.cell_size_m / 2 + 1e-9:
                raise ValueError(
                    f"obstacles.{what}.{field}: with snap_to_cells the max must be <= "
                    f"cell_size_m / 2 = {self.cell_size_m / 2}, got {top}"
                )
        snapped = cy.count * cy.snap_to_cells + bx.count * bx.snap_to_cells
        if snapped > self.shape[0] * self.shape[1]:
            raise ValueError(
                f"obstacles: snap_to_cells puts at most one obstacle per cell "
                f"({self.shape[0] * self.shape[1]} cells), got {snapped}"
            )
        for k, ob in enumerate(self.obstacles.explicit):
            if not ob.inside(self.size_m):
                raise ValueError(
                    f"obstacles.explicit.{k}.center_m: {list(ob.center_m)} is outside the "
                    f"{self.size_m[0]} x {self.size_m[1]} m arena"
                )
        return self

    @property
    def shape(self) -> tuple[int, int]:
        """(rows along y, cols along x) of the grid."""
        return (round(self.size_m[1] / self.cell_size_m), round(self.size_m[0] / self.cell_size_m))


class Lidar(_Model):
    """Planar 360-degree rangefinder LiDAR on the trunk."""

    beams: Annotated[int, Field(ge=4, le=4096)] = 360
    """Number of beams, evenly spaced over 360 degrees."""
    range_m: Annotated[float, Field(gt=0, le=100)] = 5.0
    """Maximum range l, metres (the paper: 5.0 in simulation, 2.12 in the lab)."""
    mount_height_m: Annotated[float, Field(ge=0, le=1)] = 0.1
    """Height of the scan plane above the trunk origin, metres (go1.xml's lidar site: 0.1)."""


_HalfExtent = Annotated[float, Field(ge=0, le=2)]


class Robot(_Model):
    """The robot and its sensor."""

    model: Literal["go1"] = "go1"
    """Robot model."""
    lidar: Lidar = Lidar()
    """LiDAR."""
    footprint_m: tuple[_HalfExtent, _HalfExtent] = (0.40, 0.22)
    """Half extents [x, y] of the box the body needs clear, metres (the walker keeps the Go1
    facing +x): half-length 0.3 m with thigh swing and arrival tolerance, half-width 0.15 m
    plus the same margin. A move is feasible only if this box swept along its path between
    cell centres holds no LiDAR hit. [0, 0] gives the paper's grid-only safety filter, under
    which the real body touches obstacles (docs/RESULTS.md)."""


class Explorer(_Model):
    """Which explorer picks the waypoints (always behind the safety filter)."""

    name: Literal["sga", "sga-paper", "frontier", "random"] = "sga"
    """sga (shipped policy), sga-paper (the paper's networks), frontier, random."""
    checkpoint: str | None = None
    """GNN checkpoint path (sga / sga-paper only): absolute, or relative to the working
    directory, else to the scenario file's folder; default: the shipped checkpoint."""
    greedy: bool = False
    """Learned policies take their most likely action instead of sampling."""

    @model_validator(mode="after")
    def _check(self) -> Explorer:
        if self.checkpoint is not None and self.name not in ("sga", "sga-paper"):
            raise ValueError(f"checkpoint: only for sga / sga-paper, not {self.name!r}")
        return self


class Limits(_Model):
    """When a run ends (whichever comes first)."""

    target_coverage: Annotated[float, Field(gt=0, le=1)] = 0.98
    """Coverage rho* at which the run ends with status target_reached."""
    max_decisions: Annotated[int, Field(ge=1, le=1_000_000)] = 2500
    """Decision budget n_s*; status budget_spent when used up."""
    max_sim_time_s: PosFloat = 3600.0
    """Simulated-time budget, seconds; status budget_spent when used up."""
    move_timeout_s: PosFloat = 20.0
    """Sim time allowed for one waypoint move before the walker gives up, seconds."""


class Recording(_Model):
    """The Rerun recording."""

    path: str | None = None
    """.rrd path (relative to the working directory); default runs/<name>/run.rrd."""
    body_pose_rate_hz: Annotated[float, Field(gt=0, le=500)] = 25.0
    """Rate at which the robot's body poses are logged, Hz of sim time."""


class Scenario(_Model):
    """One physics experiment."""

    name: Annotated[str, Field(min_length=1, max_length=100, pattern=r"^[A-Za-z0-9_.-]+$")]
    """Scenario name (letters, digits, _ . -); default output folder runs/<name>/."""
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0
    """Seed of every random draw (arena, start, policy sampling)."""
    arena: Arena = Arena()
    """Arena."""
    robot: Robot = Robot()
    """Robot."""
    start: Literal["random"] | tuple[Annotated[int, Field(ge=0)], Annotated[int, Field(ge=0)]] = (
        "random"
    )
    """Start cell [i (row, along y), j (column, along x)] or "random" (a free cell of the
    largest connected free region)."""
    explorer: Explorer = Explorer()
    """Explorer."""
    locomotion: Literal["legged", "planar"] = "legged"
    """legged: trot controller on the legged robot; planar: velocity-servoed trunk (NOT legged
    physics; fast)."""
    limits: Limits = Limits()
    """Stop conditions."""
    recording: Recording = Recording()
    """Recording."""

    @model_validator(mode="after")
    def _check(self) -> Scenario:
        reach = self.robot.lidar.range_m / self.arena.cell_size_m
        if reach > MAX_RANGE_CELLS:
            raise ValueError(
                f"robot.lidar.range_m: {self.robot.lidar.range_m} m is {reach:.0f} cells of "
                f"{self.arena.cell_size_m} m; at most {MAX_RANGE_CELLS} cells (memory per scan)"
            )
        if self.start != "random":
            rows, cols = self.arena.shape
            i, j = self.start
            if i >= rows or j >= cols:
                raise ValueError(
                    f"start: cell [{i}, {j}] is outside the {rows} x {cols} grid "
                    f"(i < {rows}, j < {cols})"
                )
        return self


def schema() -> dict[str, Any]:
    """JSON schema of a scenario file."""
    return Scenario.model_json_schema()


def _loc(loc: tuple[Any, ...]) -> str:
    parts = []
    for p in loc:
        # Union branch tags ("tuple[...]", "literal[...]") are pydantic internals, not fields.
        if isinstance(p, str) and ("[" in p or p in ("function-after",)):
            continue
        parts.append(str(p))
    return ".".join(parts)


def _allowed_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    """Field names of the model at ``loc`` (the parent of an unknown key)."""
    cur: Any = model
    for p in loc:
        if isinstance(p, int):
            continue
        fields = getattr(cur, "model_fields", None)
        if not fields or p not in fields:
            return []
        ann = fields[p].annotation
        cur = _model_in(ann)
        if cur is None:
            return []
    return list(getattr(cur, "model_fields", {}))


def _model_in(ann: Any) -> type[BaseModel] | None:
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return ann
    for a in getattr(ann, "__args__", ()) or ():
        m = _model_in(a)
        if m is not None:
            return m
    return None


def _message(err: dict[str, Any]) -> tuple[str, str]:
    """(field path, message) of one pydantic error, in the project's words."""
    kind = err["type"]
    ctx = err.get("ctx") or {}
    loc = tuple(err["loc"])
    got = err.get("input")
    plain = isinstance(got, str | int | float | bool | None)
    shown = json.dumps(got) if plain else type(got).__name__
    if kind == "extra_forbidden":
        allowed = _allowed_keys(Scenario, loc[:-1])
        return _loc(loc), "unknown key" + (f"; allowed: {', '.join(allowed)}" if allowed else "")
    if kind == "missing" and loc and isinstance(loc[-1], int):
        return _loc(loc[:-1]), f"must be a list of {_arity(loc[:-1])}, too few entries"
    if kind == "missing":
        return _loc(loc), "required field is missing"
    bounds = {"greater_than_equal": ">=", "greater_than": ">", "less_than_equal": "<=",
              "less_than": "<"}
    if kind in bounds:
        limit = next(iter(ctx.values()))
        return _loc(loc), f"must be {bounds[kind]} {limit}, got {shown}"
    if kind == "literal_error":
        return _loc(loc), f"must be one of {ctx.get('expected', '?')}, got {shown}"
    if kind in ("int_type", "int_from_float", "int_parsing"):
        return _loc(loc), f"must be an integer, got {shown}"
    if kind in ("float_type", "float_parsing", "finite_number"):
        return _loc(loc), f"must be a finite number, got {shown}"
    if kind in ("bool_type", "bool_parsing"):
        return _loc(loc), f"must be true or false, got {shown}"
    if kind in ("string_type",):
        return _loc(loc), f"must be a string, got {shown}"
    if kind in ("tuple_type", "list_type", "too_short", "too_long"):
        return _loc(loc), f"must be a list of {_arity(loc)}, got {shown}"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return _loc(loc), f"must be a mapping of keys, got {shown}"
    if kind == "string_pattern_mismatch":
        return _loc(loc), f"must match {ctx.get('pattern')}, got {shown}"
    if kind == "value_error":
        text = str(ctx.get("error", err["msg"]))
        field, sep, rest = text.partition(": ")
        if sep and " " not in field:
            return _loc((*loc, field)), rest
        return _loc(loc), text
    return _loc(loc), err["msg"]


def _arity(loc: tuple[Any, ...]) -> str:
    name = next((p for p in reversed(loc) if isinstance(p, str) and "[" not in p), "")
    return "[i, j] or \"random\"" if name == "start" else "two numbers [a, b]"


def _pick(errors: list[dict[str, Any]]) -> dict[str, Any]:
    """The most useful error among a union's alternatives (``start`` is str-or-pair)."""
    for e in errors:
        if "start" in e["loc"] and e["type"] == "literal_error" and len(errors) > 1:
            continue
        return e
    return errors[0]


def parse_scenario(data: Any, file: str = "<scenario>") -> Scenario:
    """Validate already-parsed YAML ``data``; raises InputError naming ``file`` and the field."""
    if not isinstance(data, dict):
        raise InputError(
            f"must be a mapping of keys (name, seed, arena, ...), got {type(data).__name__}",
            file=file,
        )
    try:
        # JSON mode: YAML lists become tuples in strict mode, and non-JSON values are rejected.
        return Scenario.model_validate_json(json.dumps(data, default=str))
    except ValidationError as err:
        field, msg = _message(_pick(err.errors(include_url=False)))
        raise InputError(msg, file=file, field=field or None) from None
    except ValueError as err:  # json.dumps of NaN keys etc.
        raise InputError(str(err), file=file) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file (InputError for any problem)."""
    p = Path(path)
    file = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("no such file", file=file) from None
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read: {err}", file=file) from None
    return parse_scenario(_yaml(text, file), file)


class _NoAliasLoader(yaml.SafeLoader):
    """SafeLoader without aliases: ``*ref`` chains expand exponentially (a "YAML bomb")."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            raise yaml.composer.ComposerError(None, None, "aliases (*name) are not allowed",
                                              mark)
        return super().compose_node(parent, index)


def _yaml(text: str, file: str) -> Any:
    try:
        return yaml.load(text, Loader=_NoAliasLoader)  # a SafeLoader: no arbitrary objects
    except RecursionError:
        raise InputError("malformed YAML: nested too deeply", file=file) from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise InputError(f"malformed YAML: {where}{problem}", file=file) from None


def scenario_sha256(path: str | Path) -> str:
    """sha256 hex digest of the scenario file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def override(scenario: Scenario, changes: dict[str, Any], file: str = "<command line>") -> Scenario:
    """A copy with dotted-path fields changed (``{"explorer.name": "frontier"}``), re-validated."""
    data = scenario.model_dump(mode="json")
    for key, value in changes.items():
        cur = data
        *head, last = key.split(".")
        for h in head:
            cur = cur[h]
        cur[last] = value
    return parse_scenario(data, file)
