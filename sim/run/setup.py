"""From a validated scenario to what a run needs: the arena spec, the start, the explorer."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from trailblaze.policy.explorers.registry import make_explorer
from trailblaze.policy.mapping.worlds import WorldError
from trailblaze.resources import CHECKPOINT_DIR
from trailblaze.sim.errors import InputError
from trailblaze.sim.run.scenario import Scenario
from trailblaze.sim.world.arena import WALL_NAMES, ArenaSpec, BoxSpec, CylinderSpec, WallSpec


def arena_spec(s: Scenario, rng: np.random.Generator) -> ArenaSpec:
    """The arena spec of a scenario's arena; cell-snapped boxes are drawn here from rng."""
    a = s.arena
    ob = a.obstacles
    circles = tuple(
        (e.center_m[0], e.center_m[1], float(e.radius_m or 0.0))
        for e in ob.explicit if e.shape == "cylinder"
    )
    boxes = tuple(
        (e.center_m[0], e.center_m[1], *(e.half_extent_m or (0.0, 0.0)))
        for e in ob.explicit if e.shape == "box"
    )
    n_cyl, n_boxes = ob.cylinders.count, ob.boxes.count
    k_cyl = n_cyl if ob.cylinders.snap_to_cells else 0
    k_box = n_boxes if ob.boxes.snap_to_cells else 0
    if k_cyl + k_box:
        # Snapped obstacles: distinct cells drawn jointly, then sizes; cylinders first.
        rows, cols = a.shape
        flat = rng.choice(rows * cols, size=k_cyl + k_box, replace=False)
        cx = (flat % cols + 0.5) * a.cell_size_m
        cy = (flat // cols + 0.5) * a.cell_size_m
        r = rng.uniform(*ob.cylinders.radius_m, size=k_cyl)
        half = rng.uniform(*ob.boxes.half_extent_m, size=(k_box, 2))
        circles += tuple((float(x), float(y), float(v))
                         for x, y, v in zip(cx[:k_cyl], cy[:k_cyl], r, strict=True))
        boxes += tuple((float(x), float(y), float(h[0]), float(h[1]))
                       for x, y, h in zip(cx[k_cyl:], cy[k_cyl:], half, strict=True))
        n_cyl -= k_cyl
        n_boxes -= k_box
    return ArenaSpec(
        size=tuple(a.size_m),
        cell=a.cell_size_m,
        cylinders=CylinderSpec(n_cyl, tuple(ob.cylinders.radius_m),
                               ob.cylinders.height_m),
        boxes=BoxSpec(n_boxes, tuple(ob.boxes.half_extent_m), ob.boxes.height_m),
        circles=circles,
        box_list=boxes,
        walls=WallSpec(a.walls.enabled, a.walls.thickness_m, a.walls.height_m),
        min_free_fraction=a.min_free_fraction,
    )


_FIELD = {
    "cylinders": "arena.obstacles.cylinders", "boxes": "arena.obstacles.boxes",
    "circles": "arena.obstacles.explicit", "box_list": "arena.obstacles.explicit",
    "obstacles": "arena.obstacles", "size": "arena.size_m", "cell": "arena.cell_size_m",
    "walls": "arena.walls", "min_free_fraction": "arena.min_free_fraction", "start": "start",
}


def input_error(err: WorldError, file: str) -> InputError:
    head = err.field.split(".")[0]
    field_path = _FIELD.get(err.field, _FIELD.get(head, "arena"))
    msg = str(err).split(": ", 1)[-1]
    return InputError(msg, file=file, field=field_path)


def resolve_checkpoint(s: Scenario, base: Path | None) -> Path:
    """The checkpoint file a GNN explorer of this scenario loads (relative to the scenario)."""
    if s.explorer.checkpoint is None:
        return CHECKPOINT_DIR / f"{s.explorer.name}.pt"
    p = Path(s.explorer.checkpoint)
    if not p.is_absolute() and base is not None and not p.exists():
        p = base / p
    return p


def load_explorer(s: Scenario, file: str, base: Path | None) -> Any:
    name = s.explorer.name
    if name in ("frontier", "random"):
        return make_explorer(name)
    ckpt = resolve_checkpoint(s, base)
    if not ckpt.is_file() and s.explorer.checkpoint is None:
        raise InputError(f"the shipped checkpoint of {name!r} ({ckpt}) is missing; train it or "
                         f"choose frontier / random / a checkpoint path", file=file,
                         field="explorer.name")
    if not ckpt.is_file():
        raise InputError(f"checkpoint {str(ckpt)!r} does not exist", file=file,
                         field="explorer.checkpoint")
    target = str(ckpt) if s.explorer.checkpoint is not None else name
    import torch

    # One small graph per decision: extra intra-op threads only contend (measured on 2 cores:
    # ~450 ms per act with 2 threads beside a training job, ~8 ms with 1).
    torch.set_num_threads(1)
    try:
        return make_explorer(target, greedy=s.explorer.greedy)
    except Exception as err:  # CheckpointError and friends: a bad file is bad input
        msg = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError(f"cannot load explorer {target!r}: {msg}", file=file,
                         field="explorer.checkpoint") from None


def wall_boxes(spec: ArenaSpec) -> np.ndarray | None:
    """(4, 6) centre + half sizes of the walls, as trailblaze.sim.world.arena builds them."""
    if not spec.walls.enabled:
        return None
    w, h = spec.size
    t, hw = spec.walls.thickness, spec.walls.height
    assert len(WALL_NAMES) == 4
    return np.array([
        [-t / 2, h / 2, hw / 2, t / 2, h / 2 + t, hw / 2],
        [w + t / 2, h / 2, hw / 2, t / 2, h / 2 + t, hw / 2],
        [w / 2, -t / 2, hw / 2, w / 2, t / 2, hw / 2],
        [w / 2, h + t / 2, hw / 2, w / 2, t / 2, hw / 2],
    ])
