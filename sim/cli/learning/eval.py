"""``trailblaze eval``: grid-world evaluation of explorers, metrics JSON and Fig. sim plots."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from trailblaze import console
from trailblaze.policy.explorers.names import EVAL_ONLY, EXPLORER_NAMES
from trailblaze.policy.explorers.plugin import FORMS, is_plugin_spec, resolve_spec
from trailblaze.sim.errors import InputError

log = console.logger(__name__)

HELP = """Evaluate one or more explorers on the same random grid worlds (the paper's
Gymnasium setting: 50 x 50 cells of 1 m, 45 circles of radius 1-3 m, LiDAR 5 m, 2,500 steps).

Writes OUT/metrics.json (docs/DESIGN.md keys) and OUT/episodes.npz for one explorer; for several
(comma-separated), OUT/<explorer>/ each plus comparison plots in OUT. Plots: coverage.png
(median coverage per step, +-1 std), coverage_box.png (coverage after 1,000 steps),
interventions_box.png (safety-filter intervention rate), fig_sim.png (all three).
"""
EXAMPLES = """\
examples:
  trailblaze eval --explorer frontier --episodes 100 --out runs/eval/frontier
  trailblaze eval --explorer sga,sga-paper,frontier,random --episodes 100 --out runs/eval/nominal
  trailblaze eval --explorer sga --size 75 75 --obstacles 100 --out runs/eval/large
  trailblaze eval --explorer utility,sga --worlds indoor --size 20 40 --out runs/eval/indoor
  trailblaze eval --explorer utility --worlds maps/ --episodes 10 --out runs/eval/my_maps
  trailblaze eval --explorer my_policy.py:MyPolicy,frontier --episodes 20 --out runs/eval/mine
  trailblaze eval --plot runs/eval/a runs/eval/b --out runs/eval/compare
"""


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "eval", help="grid-world evaluation: metrics JSON + plots", description=HELP,
        epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--explorer", default="frontier",
                   help=f"{' | '.join(EXPLORER_NAMES + EVAL_ONLY)} | a checkpoint path | an "
                   "exported policy (*.onnx) | a plugin package.module:attr or "
                   "path/to/file.py:attr (docs/PLUGINS.md); several comma-separated "
                   "(default: frontier); oracle knows the true map: a reference, never a "
                   "policy (docs/EXPLORATION.md)")
    p.add_argument("--episodes", type=int, default=100, help="worlds per explorer (default 100)")
    p.add_argument("--steps", type=int, default=2500, help="decisions per episode (default 2500)")
    p.add_argument("--size", type=int, nargs=2, default=(50, 50), metavar=("H", "W"),
                   help="grid rows and columns (default 50 50)")
    p.add_argument("--obstacles", type=int, default=45, help="circles per world (default 45)")
    p.add_argument("--radius", type=float, nargs=2, default=(1.0, 3.0), metavar=("MIN", "MAX"),
                   help="circle radius range in metres (default 1 3)")
    p.add_argument("--worlds", default="forest", metavar="forest|indoor|DIR",
                   help="forest (default: the paper's circles), indoor (generated floor plans "
                   "of --size cells of 1 m, one per seed: arena.kind indoor) or a folder of "
                   "map_server YAMLs (episode seed mod n picks the map; 1 m cells)")
    p.add_argument("--lidar-range", type=float, default=5.0, help="LiDAR range in m (default 5)")
    p.add_argument("--seed", type=int, default=1000, help="episode e uses seed + e (default 1000)")
    p.add_argument("--workers", type=int, default=0, help="worker processes (default: all cores)")
    p.add_argument("--greedy", action="store_true", help="learned policies take argmax moves")
    p.add_argument("--out", type=Path, default=None, help="output directory (default runs/eval)")
    p.add_argument("--plot", type=Path, nargs="+", default=None, metavar="DIR",
                   help="only plot existing eval directories together into --out")
    return p


def _validate(args: argparse.Namespace) -> list[str]:

    names = [n.strip() for n in str(args.explorer).split(",") if n.strip()]
    if not names:
        raise InputError(f"must name at least one explorer ({', '.join(EXPLORER_NAMES)}, a "
                         f"checkpoint file or a plugin {FORMS})", field="--explorer")
    for k, n in enumerate(names):
        if is_plugin_spec(n):
            from trailblaze.policy.explorers.plugin import PluginLoadError, load_plugin

            names[k] = resolve_spec(n)  # workers load the same file from any folder
            try:
                load_plugin(names[k])
            except PluginLoadError as err:
                raise InputError(str(err), field="--explorer") from None
        elif n not in EXPLORER_NAMES + EVAL_ONLY and not Path(n).is_file():
            raise InputError(
                f"unknown explorer {n!r}; allowed: {', '.join(EXPLORER_NAMES)}, an "
                f"existing checkpoint file, or a plugin {FORMS}", field="--explorer")
        if n.endswith(".onnx"):  # refused here, not in a worker process
            from trailblaze.policy.explorers.onnx import OnnxModelError, read_policy

            try:
                read_policy(n)
            except OnnxModelError as err:
                raise InputError(str(err), field="--explorer") from None
    checks = [
        (args.episodes >= 1, "--episodes", f"must be >= 1, got {args.episodes}"),
        (args.steps >= 1, "--steps", f"must be >= 1, got {args.steps}"),
        (min(args.size) >= 1, "--size",
         f"must be >= 1 x 1 cells, got {args.size[0]} x {args.size[1]}"),
        (args.obstacles >= 0, "--obstacles", f"must be >= 0, got {args.obstacles}"),
        (0 < args.radius[0] <= args.radius[1], "--radius",
         f"need 0 < MIN <= MAX, got {args.radius[0]} {args.radius[1]}"),
        (args.lidar_range > 0, "--lidar-range", f"must be > 0 m, got {args.lidar_range}"),
        (args.workers >= 0, "--workers", f"must be >= 0, got {args.workers}"),
    ]
    for ok, name, msg in checks:
        if not ok:
            raise InputError(msg, field=name)
    return names


def run(args: argparse.Namespace) -> int:
    from trailblaze.policy.evaluation.plots import label, load_run, plot_sim
    from trailblaze.policy.explorers.plugin import PluginRunError

    out = args.out or Path("runs/eval")
    if args.plot:
        runs = {}
        for d in args.plot:
            if not (d / "episodes.npz").is_file():
                raise InputError("no episodes.npz here (not an eval output directory)",
                                 file=str(d), field="--plot")
            name, data = load_run(d)
            runs[name] = data
        for p in plot_sim(runs, out):
            print(p)
        return 0
    names = _validate(args)
    from trailblaze.policy.evaluation.evaluate import EvalConfig, evaluate, save
    from trailblaze.policy.mapping.worlds import WorldError, generate_world

    worlds = _register_worlds(args)
    import numpy as np

    try:  # fail fast, with the option named, if no world of this kind can be drawn
        if worlds == "forest":  # --obstacles and --radius apply to the forest only
            forest = EvalConfig(size=tuple(args.size), obstacles=args.obstacles,
                                radius=tuple(args.radius)).world
            generate_world(np.random.default_rng(args.seed), forest)
    except WorldError as err:
        field = {"obstacles": "--obstacles", "size": "--size", "radius": "--radius"}.get(
            err.field, f"--{err.field}")
        raise InputError(str(err).split(": ", 1)[-1], field=field) from None
    runs = {}
    for name in names:
        cfg = EvalConfig(
            explorer=name, episodes=args.episodes, steps=args.steps, size=tuple(args.size),
            obstacles=args.obstacles, radius=tuple(args.radius), lidar_range=args.lidar_range,
            seed=args.seed, workers=args.workers, greedy=args.greedy, worlds=worlds,
        )
        try:
            results = evaluate(cfg, progress=console.interactive())
        except FileNotFoundError as err:
            raise InputError(str(err), field="--explorer") from None
        except PluginRunError as err:  # the plugin's own failure: one line, its trace at -v
            log.debug(err.detail.rstrip())
            log.error(f"trailblaze eval: error: {err}")
            return 1
        d = out if len(names) == 1 else out / _folder(name)
        m = save(d, cfg, results)
        runs[label(name)] = {"coverage": np.stack([r.coverage for r in results]),
                      "rate": np.array([r.interventions / max(r.decisions, 1) for r in results])}
        s95 = m["steps_to_coverage"]["0.95"]
        print(f"{name}: steps to 95 % median {s95['median']} (never {s95['never']}), "
              f"coverage@1000 {m['coverage_at_step']['1000'] or float('nan'):.3f}, "
              f"interventions {m['intervention_rate']['median']:.4f} -> {d / 'metrics.json'}")
    plot_sim(runs, out)
    if len(names) > 1:
        comp = {n: json.loads((out / _folder(n) / "metrics.json").read_text()) for n in names}
        (out / "comparison.json").write_text(json.dumps(comp, indent=2) + "\n")
    print(f"plots: {out / 'fig_sim.png'}")
    return 0


def _register_worlds(args: argparse.Namespace) -> str:
    """The ``--worlds`` source, registered for the evaluation (exit 2 for a bad one)."""
    if args.worlds == "forest":
        return "forest"
    from pydantic import ValidationError

    from trailblaze.policy.evaluation.evaluate import WORLD_SOURCES
    from trailblaze.policy.mapping.worlds import WorldError
    from trailblaze.sim.world.worldsets import indoor_worlds, map_worlds

    try:
        if args.worlds == "indoor":
            make = indoor_worlds(*args.size)
            make(args.seed)  # fail fast: a grid too small for a building
        elif Path(args.worlds).is_dir():
            make, _ = map_worlds(Path(args.worlds))
        else:
            raise InputError(f"must be forest, indoor or a folder of map YAMLs, got "
                             f"{args.worlds!r}", field="--worlds")
    except ValidationError as err:
        msg = err.errors(include_url=False)[0]
        raise InputError(str(msg.get("ctx", {}).get("error", msg["msg"])),
                         field="--size") from None
    except (WorldError, FileNotFoundError) as err:
        raise InputError(str(err), field="--worlds") from None
    WORLD_SOURCES[args.worlds] = make
    return args.worlds


def _folder(name: str) -> str:
    """The output folder of one explorer among several: its name, a checkpoint's stem, an
    export's file name (``sga.onnx`` beside ``sga``), a plugin's file stem or module and
    attribute (``greedy_unknown-GreedyUnknown``)."""
    if is_plugin_spec(name):
        target, _, attr = name.rpartition(":")
        return f"{Path(target).stem if target.endswith('.py') else target}-{attr}"
    return Path(name).name if name.endswith(".onnx") else Path(name).stem
