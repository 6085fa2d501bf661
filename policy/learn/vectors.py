"""Test vectors of an exported policy (``trailblaze export`` writes ``MODEL.vectors.npz``
beside ``MODEL.onnx``; docs/ONNX.md): a few real observations, the ONNX inputs by name, the
map and pose they were built from, and the logits the trained network gives for them, so a
robot-side runtime (or observation builder) can check itself against the validated policy.

Layout (``numpy.load``, no pickles): ``count`` (n); for each i < n: ``x_i``, ``edge_index_i``,
``edge_attr_i``, ``action_mask_i`` (the ONNX inputs), ``logits_i`` (9,) float32 (-inf where the
masked policy rules a move out), ``state_i`` (the tri-state map the graph was built from, -1
/ 0 / 1), ``cell_i`` (row, column), ``visits_i`` (decisions at each cell, this one included),
``step_i`` (decisions before it); ``observation``, ``k``, ``max_frontiers``, ``source_sha256``.
The observations come from one grid-world episode the policy explores greedily (seed
``SEED``), at the decisions ``AT``; the inputs are built by the public
``policy.explorers.onnx.build_observation`` (``trailblaze.deploy``), the logits by the
checkpoint's own torch network.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from trailblaze.policy.explorers.gnn import GNNExplorer
from trailblaze.policy.explorers.onnx import build_observation
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.model.networks import ActorCritic, to_batch

SEED = 0
"""The grid world's episode seed."""
AT = (0, 15, 40, 90)
"""The decisions whose observations are kept."""


def vectors_path(onnx_path: str | Path) -> Path:
    """``MODEL.vectors.npz`` of ``MODEL.onnx``."""
    p = Path(onnx_path)
    return p.with_name(p.stem + ".vectors.npz")


def write_vectors(ac: ActorCritic, meta: dict, source_sha256: str, out: str | Path) -> Path:
    """Write the test vectors of ``ac`` to ``out``; returns it."""
    gnn = GNNExplorer(ac, meta, greedy=True)
    gnn.reset(np.random.default_rng(SEED))
    b = gnn.builder
    env = GridExploreEnv()
    env.reset(seed=SEED)
    arrays: dict[str, np.ndarray] = {}
    n = 0
    for t in range(max(AT) + 1):
        view = env.view()
        if t in AT:
            inputs = build_observation(view.state, view.cell, view.visits,
                                       observation=b.observation, max_frontiers=b.max_frontiers,
                                       k=b.k)
            pad = b.pad(gnn._graph(view))
            with torch.no_grad():
                logits = ac.policy(to_batch({k: torch.as_tensor(v[None]) for k, v in
                                             pad.items()}))[0][0].numpy().astype(np.float32)
            for k, v in inputs.items():
                arrays[f"{k}_{n}"] = v
            arrays.update({f"logits_{n}": logits, f"state_{n}": np.array(view.state),
                           f"cell_{n}": np.array(view.cell, dtype=np.int64),
                           f"visits_{n}": np.array(view.visits), f"step_{n}": np.int64(t)})
            n += 1
        if env.step(gnn.act(view))[2]:  # terminated: no more observations to take
            break
    out = Path(out)
    np.savez(out, count=np.int64(n), observation=np.str_(b.observation), k=np.int64(b.k),
             max_frontiers=np.int64(b.max_frontiers), source_sha256=np.str_(source_sha256),
             **arrays)
    return out
