"""Scenario files read, validated and overridden: one line naming the file, the field path and
the allowed values for anything wrong (``trailblaze.sim.errors.InputError``).

The models are in ``trailblaze.sim.scenario.model`` (re-exported here); ``trailblaze run
--schema`` prints their JSON schema. A scenario is named by a path or, for the shipped ones
(``trailblaze scenarios``), by name.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from trailblaze.resources import shipped_scenarios
from trailblaze.sim.errors import InputError
from trailblaze.sim.scenario.model import (
    LOCOMOTION_MODES,
    MAX_RANGE_CELLS,
    Scenario,
    schema,
)
from trailblaze.sim.scenario.provenance import sha256_file
from trailblaze.sim.world.spec import MAX_CELLS

__all__ = ["LOCOMOTION_MODES", "MAX_CELLS", "MAX_RANGE_CELLS", "Scenario", "load_scenario",
           "override", "apply_options", "parse_scenario", "parse_set", "resolve_scenario",
           "scenario_sha256", "schema"]

_YAML_KIND = {list: "a list", str: "a string", int: "a number", float: "a number",
              bool: "true / false"}


def _loc(loc: tuple[Any, ...]) -> str:
    parts = []
    for p in loc:
        # Union branch tags ("tuple[...]", "literal[...]") are pydantic internals, not fields.
        if isinstance(p, str) and ("[" in p or p in ("function-after",)):
            continue
        # A user's odd key (a newline, a space) is quoted, so the message stays one line.
        text = str(p)
        parts.append(text if text.replace("_", "").replace("-", "").replace(".", "").isalnum() and
                     text.isascii() else json.dumps(text))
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
    if data is None:
        raise InputError("the file is empty (or only comments); expected a mapping of keys "
                         "with at least a name, e.g. 'name: my_run' (fields: docs/SCENARIOS.md)",
                         file=file)
    if not isinstance(data, dict):
        got = _YAML_KIND.get(type(data), type(data).__name__)
        raise InputError(f"must be a mapping of keys (name, seed, arena, ...), got {got}",
                         file=file)
    try:
        # JSON mode: YAML lists become tuples in strict mode, and non-JSON values are rejected.
        return Scenario.model_validate_json(json.dumps(data, default=str))
    except ValidationError as err:
        field, msg = _message(_pick(err.errors(include_url=False)))
        raise InputError(msg, file=file, field=field or None) from None
    except ValueError as err:  # json.dumps of NaN keys etc.
        raise InputError(str(err), file=file) from None


def resolve_scenario(arg: str | Path) -> str:
    """The file a command-line SCENARIO means: an existing file (as given), else a shipped
    scenario of that name (``quick``), else the path itself (``load_scenario`` then says what
    is wrong). A bare name that is neither: InputError listing the shipped names."""
    p = Path(arg)
    if p.is_file():
        return str(arg)
    shipped = shipped_scenarios()
    if str(arg) in shipped:
        return str(shipped[str(arg)])
    if p.suffix in (".yaml", ".yml") or len(p.parts) > 1 or p.exists():
        return str(arg)
    raise InputError(f"no such file and no shipped scenario of that name; shipped: "
                     f"{', '.join(shipped)} (trailblaze scenarios describes them)", file=str(arg))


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
    """SafeLoader without anchors and aliases: ``*ref`` chains expand exponentially (a "YAML
    bomb"), so both are refused on purpose, with their own message."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
            raise _AnchorRefused(event.start_mark)
        return super().compose_node(parent, index)


class _AnchorRefused(Exception):
    def __init__(self, mark: Any) -> None:
        super().__init__(f"line {mark.line + 1}, column {mark.column + 1}")


def _yaml(text: str, file: str, field: str | None = None) -> Any:
    try:
        return yaml.load(text, Loader=_NoAliasLoader)  # a SafeLoader: no arbitrary objects
    except _AnchorRefused as err:
        raise InputError(f"YAML anchors and aliases (&name, *name) are not allowed ({err}); "
                         "write the values out", file=file, field=field) from None
    except RecursionError:
        raise InputError("malformed YAML: nested too deeply", file=file, field=field) from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise InputError(f"malformed YAML: {where}{problem}", file=file, field=field) from None


def scenario_sha256(path: str | Path) -> str:
    """sha256 hex digest of the scenario file's bytes."""
    return sha256_file(Path(path))


def override(scenario: Scenario, changes: dict[str, Any], file: str = "<command line>") -> Scenario:
    """A copy with dotted-path fields changed (``{"explorer.name": "frontier"}``), re-validated.
    An unknown path is an InputError naming it and the allowed keys."""
    data = scenario.model_dump(mode="json")
    for key, value in changes.items():
        _assign(data, key, value, file)
    return parse_scenario(data, file)


def _assign(data: dict[str, Any], key: str, value: Any, file: str) -> None:
    parts = key.split(".")
    if not all(parts):
        raise InputError("not a dotted field path (e.g. limits.max_decisions)", file=file,
                         field=key)
    cur: Any = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        here = ".".join(parts[: depth + 1])
        if isinstance(cur, list) and part.isdigit() and int(part) < len(cur):
            part = int(part)  # type: ignore[assignment]
        elif isinstance(cur, list) or not isinstance(cur, dict):
            what = f"a list of {len(cur)}" if isinstance(cur, list) else "a value, not a section"
            raise InputError(f"{'.'.join(parts[:depth])} is {what}; no {parts[depth]!r} in it",
                             file=file, field=here)
        elif part not in cur and not last:
            allowed = _allowed_keys(Scenario, tuple(parts[:depth]))
            raise InputError(f"unknown key {part!r}" + (f"; allowed: {', '.join(allowed)}"
                                                         if allowed else ""),
                             file=file, field=here)
        if last:
            cur[part] = value
        else:
            cur = cur[part]


def parse_set(items: list[str] | None) -> dict[str, Any]:
    """``--set KEY=VALUE`` entries -> {dotted key: value}; values are YAML (``3``, ``planar``,
    ``[10, 10]``, ``null``)."""
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise InputError(f"expected KEY=VALUE with a dotted field path, e.g. "
                             f"limits.max_decisions=100, got {item!r}", field="--set")
        out[key] = _yaml(text, "", field=f"--set {key}")
    return out


def apply_options(scenario: Scenario, changes: dict[str, Any], options: dict[str, str],
                  file: str | None = None) -> Scenario:
    """``override`` for command-line options: ``options`` maps each changed dotted key to the
    option that set it (``--seed``, ``--set arena.size_m``); an error names that option (and
    the field, when it is another one), prefixed with ``file`` when given."""
    try:
        return override(scenario, changes, file="command line")
    except InputError as err:
        field = err.field or ""
        msg = str(err).split(": ", 2)[-1] if err.field else str(err).split(": ", 1)[-1]
        exact = options.get(field) or next(
            (o for k, o in options.items() if k.startswith(field + ".")), None)
        inside = [o for k, o in options.items() if field.startswith(k + ".")]
        if exact or (inside and not inside[0].startswith("--set")):
            where = exact or inside[0]
            if not where.startswith("--set") and where[2:].replace("-", "_") != field:
                where = f"{where} ({field})"  # a shortcut: name the field it sets too
        elif inside:
            where = f"{inside[0]}: {field}"
        else:
            labels = " / ".join(dict.fromkeys(options.values())) or "command line"
            where = f"{labels}: {field}" if field else labels
        raise InputError(msg, file=file, field=where) from None


