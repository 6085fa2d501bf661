"""A sweep's plan: every scenario x seed as one ``RunSpec``, checked before anything runs;
the command-line options (``--seeds``, ``--explorer``...) as seeds and field overrides."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from trailblaze.policy.explorers.plugin import is_plugin_spec, resolve_spec
from trailblaze.policy.explorers.registry import LEARNED
from trailblaze.sim.episode.build import explorer_file, load_explorer, resolve_checkpoint
from trailblaze.sim.errors import InputError
from trailblaze.sim.scenario.loading import load_scenario, override
from trailblaze.sim.scenario.provenance import sha256_file, versions


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a scenario file at a seed, with the sweep's field overrides."""

    scenario_path: str
    """Absolute path of the scenario YAML (workers read it; on Ray every node needs it)."""
    name: str
    """The scenario's name (folder of its results)."""
    seed: int
    """Seed; replaces the scenario's own."""
    overrides: tuple[tuple[str, Any], ...] = ()
    """Dotted scenario fields and values (``limits.max_decisions``...), applied after the seed."""
    scenario_sha256: str = ""
    """sha256 of the scenario file's bytes when the sweep was planned."""
    rrd_path: str | None = None
    """Recording to write, or None."""
    locomotion: str = ""
    """The locomotion the run walks with (the scenario's, after the overrides)."""
    explorer: str = ""
    """The explorer it runs (name, plugin spec or checkpoint path, after the overrides)."""
    explorer_sha256: str | None = None
    """sha256 of the explorer's file when planned (``setup.explorer_file``; None: built-in)."""
    version: str = ""
    """The trailblaze version that planned it."""

    def identity(self) -> dict[str, Any]:
        """What a stored result must match to be reused by a resumed sweep: everything that
        decides the run (the scenario file and its overrides, the seed, the locomotion, the
        explorer and its file's digest, the package version)."""
        return {"scenario_sha256": self.scenario_sha256, "seed": self.seed,
                "overrides": {k: v for k, v in self.overrides},
                "locomotion": self.locomotion, "explorer": self.explorer,
                "explorer_sha256": self.explorer_sha256, "trailblaze": self.version}


def parse_seeds(text: str) -> range:
    """``"A:B"`` -> seeds A..B-1 (half-open, like Python); ``"N"`` -> just N."""
    a, sep, b = text.partition(":")
    try:
        lo = int(a)
        hi = int(b) if sep else lo + 1
    except ValueError:
        raise InputError(f"must be A:B (seeds A to B-1) or N, got {text!r}",
                         field="--seeds") from None
    if lo < 0 or hi <= lo:
        raise InputError(f"need 0 <= A < B, got {text!r}", field="--seeds")
    return range(lo, hi)


def field_overrides(explorer: str | None = None, locomotion: str | None = None,
                    max_decisions: int | None = None, greedy: bool = False) -> dict[str, Any]:
    """Scenario field overrides of the sweep's command-line options (as ``trailblaze run``)."""
    out: dict[str, Any] = {}
    if explorer is not None:
        if is_plugin_spec(explorer):
            out["explorer.name"] = resolve_spec(explorer)
            out["explorer.checkpoint"] = None
        elif explorer.endswith((".pt", ".onnx")) or "/" in explorer:
            out["explorer.name"] = "sga"
            out["explorer.checkpoint"] = str(Path(explorer).resolve())
        else:
            out["explorer.name"] = explorer
            out["explorer.checkpoint"] = None
    if locomotion is not None:
        out["locomotion"] = locomotion
    if greedy:
        out["explorer.greedy"] = True
    if max_decisions is not None:
        out["limits.max_decisions"] = max_decisions
    return out


def plan(paths: Sequence[str | Path], seeds: Iterable[int], overrides: dict[str, Any],
         out_dir: str | Path, recordings: bool = False) -> list[RunSpec]:
    """Every scenario x seed; scenario files and overrides are validated here (InputError)."""

    seeds = list(seeds)
    out = Path(out_dir).resolve()
    specs: list[RunSpec] = []
    names: dict[str, str] = {}
    for path in paths:
        s = load_scenario(path)
        try:
            first = override(s, {**overrides, "seed": seeds[0]}, file="command line")
        except InputError as err:
            raise InputError(str(err).split(": ", 2)[-1], file=str(path),
                             field=f"override {err.field}") from None
        _check_checkpoint(first, Path(path))
        if s.name in names:
            raise InputError(f"two scenarios are named {s.name!r} ({names[s.name]} and {path}); "
                             "results are filed by name", file=str(path), field="name")
        names[s.name] = str(path)
        p = Path(path).resolve()
        sha = sha256_file(p)
        ex = first.explorer.checkpoint or first.explorer.name
        _, ex_sha = explorer_file(first.explorer.name, first.explorer.checkpoint, p.parent)
        version = versions()["trailblaze"]
        for seed in seeds:
            rrd = out / "recordings" / s.name / f"{seed}.rrd" if recordings else None
            specs.append(RunSpec(str(p), s.name, seed, tuple(overrides.items()), sha,
                                 str(rrd) if rrd else None, first.locomotion, ex, ex_sha,
                                 version))
    return specs


def _check_checkpoint(s: Any, path: Path) -> None:
    """A GNN explorer's checkpoint must exist, a plugin must load, before a sweep starts
    (every run would fail)."""
    if is_plugin_spec(s.explorer.name):
        load_explorer(s, str(path), path.resolve().parent)
    if s.explorer.name not in LEARNED:
        return

    ckpt = resolve_checkpoint(s, path.resolve().parent)
    if not ckpt.is_file():
        raise InputError(f"checkpoint {str(ckpt)!r} does not exist", file=str(path),
                         field="explorer.checkpoint")
