"""``trailblaze scenarios``: the shipped scenarios, by name, with what each one is."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from trailblaze.resources import shipped_scenarios

HELP = "list the shipped scenarios (run one by name: trailblaze run NAME)"
EXAMPLES = """\
examples:
  trailblaze scenarios                 name, arena, obstacles and a line on each
  trailblaze scenarios --json          the same as a JSON list
  trailblaze run quick                 run one by its name
  trailblaze sweep lab_4x5 lab_6x5 --seeds 0:10
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "scenarios", help=HELP, epilog=EXAMPLES,
        description="The scenario files shipped with the package: their names (which `run` "
        "and `sweep` accept in place of a path), arena sizes, obstacles and the first line of "
        "each file's header comment. Fields: docs/SCENARIOS.md.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--json", action="store_true", help="print a JSON list")
    return p


def describe(name: str, path: Path) -> dict[str, Any]:
    """One shipped scenario: name, path, one-line description, arena size and obstacles."""
    from trailblaze.sim.scenario.loading import load_scenario

    s = load_scenario(path)
    a = s.arena
    ob = a.obstacles
    parts = [f"{ob.cylinders.count} cylinders" if ob.cylinders.count else "",
             f"{ob.boxes.count} boxes" if ob.boxes.count else "",
             f"{len(ob.explicit)} placed" if ob.explicit else ""]
    return {"name": name, "path": str(path), "description": first_comment(path, s.name),
            "arena_m": list(a.size_m), "cell_m": a.cell_size_m,
            "obstacles": ({"indoor": "a generated building", "map": "a map file"}.get(a.kind)
                          or ", ".join(p for p in parts if p) or "none")}


def first_comment(path: Path, name: str) -> str:
    """The file's first comment line, without the ``# name:`` lead and a trailing comma."""
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            text = line.lstrip("#").strip()
            if text.lower().startswith(f"{name.lower()}:"):
                text = text[len(name) + 1:].strip()
            return text.rstrip(",;: ")
    return ""


def run(args: argparse.Namespace) -> int:

    rows = [describe(n, p) for n, p in shipped_scenarios().items()]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    table = [(r["name"], f"{r['arena_m'][0]:g} x {r['arena_m'][1]:g} m", r["obstacles"],
              r["description"]) for r in rows]
    head = ("name", "arena", "obstacles", "description")
    widths = [max(len(t[k]) for t in [head, *table]) for k in range(3)]
    for t in [head, *table]:
        print("  ".join(f"{c:<{w}}" for c, w in zip(t[:3], widths, strict=True)) + "  " + t[3])
    return 0
