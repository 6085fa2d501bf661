"""ONNX export: the exported model (run by onnxruntime) against the torch and numpy policies."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch

from trailblaze.policy.explorers.gnn import load_gnn_explorer
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.mapping.actions import N_ACTIONS
from trailblaze.policy.model.checkpoints import load_checkpoint
from trailblaze.policy.model.infer import CompactGraph
from trailblaze.policy.model.networks import to_batch
from trailblaze.policy.model.onnx_export import feature_names
from trailblaze.resources import CHECKPOINT_DIR

torch.set_num_threads(1)


def _graphs(explorer, seeds=(11, 12), steps: int = 200, every: int = 4) -> list:
    """Unpadded graphs of real grid episodes (the explorer's own sampled moves)."""
    out = []
    explorer.reset(np.random.default_rng(0))
    for seed in seeds:
        env = GridExploreEnv()
        env.reset(seed=seed)
        for t in range(steps):
            view = env.view()
            if t % every == 0:
                out.append(explorer._graph(view))
            env.step(explorer.act(view))
    return out


@pytest.mark.parametrize("name", ["sga", "sga-paper"])
def test_logits_and_value_match_torch_and_numpy(name: str, exported: dict[str, Path]) -> None:
    gnn = load_gnn_explorer(name)
    sess = ort.InferenceSession(str(exported[name]), providers=["CPUExecutionProvider"])
    graphs = _graphs(gnn)
    sizes = {(g.x.shape[0], g.edge_index.shape[1]) for g in graphs}
    assert len(sizes) > 20 and max(n for n, _ in sizes) > 100  # dynamic node/edge counts
    worst = 0.0
    for g in graphs:
        logits, value = sess.run(None, {"x": g.x, "edge_index": g.edge_index,
                                        "edge_attr": g.edge_attr,
                                        "action_mask": g.feasible.astype(np.float32)})
        assert logits.shape == (N_ACTIONS,) and value.shape == (1,)
        ref, _ = gnn.fast.logits(CompactGraph.from_graphs([g]), attention=False)
        b = to_batch({k: torch.as_tensor(v[None]) for k, v in gnn.builder.pad(g).items()})
        with torch.no_grad():
            ref_t = gnn.ac.policy(b)[0][0].numpy()
            v_t = float(gnn.ac.critic(b)[0])
        finite = np.isfinite(ref[0])
        np.testing.assert_array_equal(np.isfinite(logits), finite)  # same masked moves
        np.testing.assert_array_equal(np.isfinite(ref_t), finite)
        # float32 throughout: 1e-5 absolute, or a few float32 ulps of logits near -20 or below
        np.testing.assert_allclose(logits[finite], ref[0][finite], rtol=2e-6, atol=1e-5)
        np.testing.assert_allclose(logits[finite], ref_t[finite], rtol=2e-6, atol=1e-5)
        assert abs(float(value[0]) - v_t) < 1e-5
        worst = max(worst, float(np.abs(logits[finite] - ref[0][finite]).max()))
    assert worst > 0 or len(graphs) > 50  # compared real numbers, not an empty loop
    masked = gnn.ac.cfg.mask_infeasible
    assert masked == (name == "sga")


def test_metadata_is_the_observation_contract(exported: dict[str, Path]) -> None:
    for name, path in exported.items():
        model = onnx.load(str(path))
        meta = {p.key: p.value for p in model.metadata_props}
        ckpt = load_checkpoint(CHECKPOINT_DIR / f"{name}.pt")[1]
        assert meta["observation"] == ckpt["observation"]
        assert meta["node_features"].split(",") == list(feature_names(ckpt["observation"]))
        assert len(meta["node_features"].split(",")) == ckpt["net"]["in_features"]
        assert len(meta["edge_attributes"].split(",")) == ckpt["net"]["edge_dim"]
        assert meta["reward"] == ckpt["reward"] and meta["trailblaze.version"] == "test"
        import hashlib

        digest = hashlib.sha256((CHECKPOINT_DIR / f"{name}.pt").read_bytes()).hexdigest()
        assert meta["source_sha256"] == digest
        assert [i.name for i in model.graph.input] == ["x", "edge_index", "edge_attr",
                                                       "action_mask"]
        dims = [d.dim_param or d.dim_value for d in model.graph.input[0].type.tensor_type.shape.dim]
        assert dims == ["nodes", ckpt["net"]["in_features"]]
