"""``trailblaze map``: draw a map file, or the arena a scenario builds, to a PNG, to check an
import (or a generated building) before running it."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from trailblaze.sim.errors import InputError

HELP = "draw a map file or a scenario's arena cells to a PNG"
EXAMPLES = """\
examples:
  trailblaze map floor.yaml --out floor.png                  a map_server map, at 0.5 m cells
  trailblaze map floor.yaml --cell-size 0.25 --out f.png     the same at 0.25 m cells
  trailblaze map plan.png --resolution 0.05 --out cells.png  a plain image with its resolution
  trailblaze map indoor/office --seed 3 --out office3.png    the building seed 3 draws
"""
SOLID_RGB = (25, 25, 30)
FREE_RGB = (240, 240, 235)
START_RGB = (220, 60, 40)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "map", help=HELP, epilog=EXAMPLES,
        description="Draw the cells an arena is built from to a PNG: a map_server YAML or a "
        "PGM / PNG image as `arena.kind: map` reads it (free light, solid dark: occupied and "
        "unknown alike), or the arena a scenario file (or shipped name) builds for a seed, "
        "with its obstacles outlined, its materials coloured and the start marked. Prints "
        "the grid's size, the map-frame corner and the wall boxes.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("source", metavar="FILE|SCENARIO",
                   help="a map .yaml / .pgm / .png, or a scenario file or shipped name")
    p.add_argument("--out", required=True, help="the PNG to write")
    p.add_argument("--cell-size", type=float, default=0.5,
                   help="cell size for a map file, metres (default 0.5)")
    p.add_argument("--resolution", type=float, default=None,
                   help="metres per pixel of a plain image (a YAML gives its own)")
    p.add_argument("--seed", type=int, default=None, help="the scenario's seed (default: its own)")
    return p


def run(args: argparse.Namespace) -> int:
    from trailblaze.policy.mapping.worlds import WorldError
    from trailblaze.sim.episode.build import input_error
    from trailblaze.sim.episode.runner import build_setting
    from trailblaze.sim.scenario.loading import load_scenario, override, resolve_scenario
    from trailblaze.sim.world.arena import build_arena
    from trailblaze.sim.world.spec import ArenaSpec

    src = str(args.source)
    start = None
    if Path(src).suffix.lower() in (".pgm", ".png") or _is_map_yaml(src):
        if not (args.cell_size > 0):
            raise InputError(f"must be > 0 metres, got {args.cell_size}", field="--cell-size")
        if args.resolution is not None and not args.resolution > 0:
            raise InputError(f"must be > 0 metres per pixel, got {args.resolution}",
                             field="--resolution")
        spec = ArenaSpec(kind="map", cell_size_m=float(args.cell_size),
                         map={"file": str(Path(src).resolve()),
                              "resolution_m": args.resolution})
        try:
            arena = build_arena(spec, None)  # type: ignore[arg-type]
        except WorldError as err:
            raise input_error(err, src) from None
    else:
        path = resolve_scenario(src)
        s = load_scenario(path)
        if args.seed is not None:
            s = override(s, {"seed": args.seed}, file="--seed")
        arena, start, _ = build_setting(s, str(path))
    draw(arena, start, Path(args.out))
    rows, cols = arena.grid.shape
    print(f"{rows} x {cols} cells of {arena.grid.resolution} m ({arena.spec.size_m[0]} x "
          f"{arena.spec.size_m[1]} m), corner at map ({arena.offset_m[0]:.3f}, "
          f"{arena.offset_m[1]:.3f}), {len(arena.world.boxes)} boxes, "
          f"{int(arena.world.free.sum())} free cells -> {args.out}")
    return 0


def _is_map_yaml(src: str) -> bool:
    """A YAML with an ``image`` key is a map_server map; anything else a scenario."""
    p = Path(src)
    if p.suffix.lower() not in (".yaml", ".yml") or not p.is_file():
        return False
    import yaml

    try:
        doc = yaml.safe_load(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return False
    return isinstance(doc, dict) and "image" in doc and "name" not in doc


def draw(arena: Any, start: tuple[int, int] | None, out: Path) -> None:
    """The arena's cells (row 0 at the bottom), obstacles outlined, start marked."""
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.patches import Circle, Rectangle

    from trailblaze.sim.world.arena import MATERIAL_RGBA

    g = arena.grid
    img = np.where(arena.world.occupied[..., None], np.array(SOLID_RGB),
                   np.array(FREE_RGB)).astype(np.uint8)
    w, h = g.size_m
    fig, ax = plt.subplots(figsize=(min(14, 2 + w / 1.5), min(10, 1.5 + h / 1.5)), dpi=110)
    ax.imshow(img, origin="lower", extent=(0, w, 0, h), interpolation="nearest")
    for k, (cx, cy, hx, hy) in enumerate(arena.world.boxes):
        mat = arena.materials[k] if arena.materials else "matte"
        colour = MATERIAL_RGBA.get(mat, (0.8, 0.5, 0.2, 1.0))[:3] if mat != "matte" else (
            0.8, 0.5, 0.2)
        ax.add_patch(Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, fill=mat != "matte",
                               ec=colour, fc=colour, lw=0.8, alpha=0.9))
    for cx, cy, r in arena.world.circles:
        ax.add_patch(Circle((cx, cy), max(r, 0.03), color=(0.8, 0.3, 0.1)))
    for cx, cy, _, hx, hy, _ in arena.tops:
        ax.add_patch(Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, fill=False, ec=(0.5, 0.3, 0.1),
                               ls="--", lw=0.8))
    for cx, cy, hx, hy in arena.holes:  # drop-offs: black, hatched
        ax.add_patch(Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, fc=(0, 0, 0), ec=(0.9, 0.1, 0.1),
                               hatch="xx", lw=1.0))
    if start is not None:
        x, y = g.cell_center(*start)
        ax.plot([x], [y], "o", color=np.array(START_RGB) / 255, ms=8)
    ax.set_xlabel("x [m] (arena frame; map frame = arena + corner)")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{g.rows} x {g.cols} cells of {g.resolution} m")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
