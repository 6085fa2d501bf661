"""The ONNX explorer: same greedy and sampled moves as the shipped policy; bad files refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
import pytest
import torch

from trailblaze.policy.explorers.gnn import load_gnn_explorer
from trailblaze.policy.explorers.onnx import OnnxExplorer, OnnxModelError
from trailblaze.policy.explorers.registry import make_explorer
from trailblaze.policy.gridworld.env import GridExploreEnv

torch.set_num_threads(1)


def _episode(explorer, seed: int, steps: int) -> tuple[list[int], list[np.ndarray]]:
    env = GridExploreEnv()
    env.reset(seed=seed)
    explorer.reset(np.random.default_rng([seed, 7]))
    moves, probs = [], []
    for _ in range(steps):
        a = explorer.act(env.view())
        moves.append(a)
        probs.append(explorer.last_probs)
        env.step(a)
    return moves, probs


@pytest.mark.parametrize("name", ["sga", "sga-paper"])
@pytest.mark.parametrize("greedy", [True, False])
def test_same_moves_as_the_shipped_policy(name: str, greedy: bool,
                                          exported: dict[str, Path]) -> None:
    ox = make_explorer(str(exported[name]), greedy=greedy)
    assert isinstance(ox, OnnxExplorer) and ox.observation_kind == ("trailblaze" if name == "sga"
                                                                    else "paper")
    gnn = load_gnn_explorer(name, greedy=greedy)
    steps = 400 if greedy else 150
    for seed in (21, 22):
        ours, p_ours = _episode(ox, seed, steps)
        ref, p_ref = _episode(gnn, seed, steps)
        assert ours == ref  # whole episodes: every decision the same
        np.testing.assert_allclose(np.array(p_ours), np.array(p_ref), atol=1e-5)
    assert len(set(ref)) > 3


def test_bad_files_are_refused_in_one_line(tmp_path: Path, exported: dict[str, Path]) -> None:
    text = tmp_path / "text.onnx"
    text.write_text("not a model\n")
    # A valid ONNX model that is not a Trailblaze policy: y = x + x.
    x = onnx.helper.make_tensor_value_info("x", onnx.TensorProto.FLOAT, [None, 3])
    y = onnx.helper.make_tensor_value_info("y", onnx.TensorProto.FLOAT, [None, 3])
    graph = onnx.helper.make_graph([onnx.helper.make_node("Add", ["x", "x"], ["y"])], "g",
                                   [x], [y])
    other = tmp_path / "other.onnx"
    onnx.save(onnx.helper.make_model(graph, opset_imports=[onnx.helper.make_opsetid("", 18)]),
              str(other))
    cases = {tmp_path / "missing.onnx": "no such ONNX file", text: "not an ONNX file",
             other: "not a Trailblaze policy"}
    for path, needle in cases.items():
        with pytest.raises(OnnxModelError) as err:
            OnnxExplorer(path)
        assert needle in str(err.value) and "\n" not in str(err.value)
