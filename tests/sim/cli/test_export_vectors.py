"""``trailblaze export`` writes ``MODEL.vectors.npz``: onnxruntime, fed its inputs, gives its
logits within 1e-4, and the public observation builder rebuilds its inputs from its map and
pose."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trailblaze.deploy import build_observation
from trailblaze.sim.cli import main

ort = pytest.importorskip("onnxruntime")
INPUTS = ("x", "edge_index", "edge_attr", "action_mask")


@pytest.mark.parametrize("name", ["sga", "sga-paper"])
def test_vectors_reproduce_through_onnxruntime(name: str, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    model = tmp_path / f"{name}.onnx"
    assert main(["-q", "export", name, "--out", str(model)]) == 0
    vec_path = tmp_path / f"{name}.vectors.npz"
    assert str(vec_path) in capsys.readouterr().out
    vec = np.load(vec_path, allow_pickle=False)
    n = int(vec["count"])
    assert n >= 3
    sess = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    assert [i.name for i in sess.get_inputs()] == list(INPUTS)
    sizes = set()
    for i in range(n):
        feed = {k: vec[f"{k}_{i}"] for k in INPUTS}
        sizes.add(feed["x"].shape[0])
        logits = sess.run(["logits"], feed)[0]
        want = vec[f"logits_{i}"]
        finite = np.isfinite(want)
        assert finite.sum() >= 2
        np.testing.assert_array_equal(np.isfinite(logits), finite)
        np.testing.assert_allclose(logits[finite], want[finite], rtol=0, atol=1e-4)
        # The same inputs again from the map and the pose they were built from.
        again = build_observation(vec[f"state_{i}"], tuple(vec[f"cell_{i}"]), vec[f"visits_{i}"],
                                  observation=str(vec["observation"]),
                                  max_frontiers=int(vec["max_frontiers"]), k=int(vec["k"]))
        for k in INPUTS:
            np.testing.assert_array_equal(again[k], feed[k])
    assert len(sizes) == n  # different maps, different graph sizes
    # A wrong observation fails the check: the vectors are not trivially matched.
    bad = {k: vec[f"{k}_{n - 1}"].copy() for k in INPUTS}
    bad["x"][:, 4:8] = bad["x"][:, 4:8][::-1]
    assert not np.allclose(sess.run(["logits"], bad)[0], vec[f"logits_{n - 1}"], atol=1e-4,
                           equal_nan=True)
