"""Checkpoints: plain-tensor round trip, code-running pickles and wrong shapes refused."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
import torch

from trailblaze.policy.explorers.gnn import GNNExplorer, load_gnn_explorer, shipped_checkpoint
from trailblaze.policy.explorers.registry import LEARNED
from trailblaze.policy.graph.extended import N_FEATURES
from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.model.checkpoints import CheckpointError, load_checkpoint, save_checkpoint
from trailblaze.policy.model.networks import PAPER_NET, ActorCritic, trailblaze_net

torch.set_num_threads(1)


def _save(tmp_path: Path, observation: str = "paper") -> Path:
    torch.manual_seed(1)
    cfg = PAPER_NET if observation == "paper" else trailblaze_net(N_FEATURES, 2)
    ac = ActorCritic(cfg)
    path = tmp_path / "policy.pt"
    save_checkpoint(ac, {"reward": "sga", "observation": observation, "net": cfg.to_dict(),
                         "max_frontiers": 256, "k": 3}, path)
    return path


def test_round_trip(tmp_path):
    path = _save(tmp_path)
    ac, meta = load_checkpoint(path)
    torch.manual_seed(1)
    ref = ActorCritic(PAPER_NET).state_dict()
    for k, v in ac.state_dict().items():
        torch.testing.assert_close(v, ref[k])
    assert meta["reward"] == "sga"
    raw = torch.load(path, weights_only=True)
    assert all(isinstance(v, torch.Tensor) for v in raw.values())


class _Evil:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def test_code_running_pickle_is_refused(tmp_path):
    path = _save(tmp_path)
    marker = tmp_path / "pwned"
    torch.save({"conv": _Evil(marker)}, path)
    with pytest.raises(CheckpointError, match="not a plain-tensor checkpoint"):
        load_checkpoint(path)
    assert not marker.exists()


def test_wrong_shapes_are_refused(tmp_path):
    path = _save(tmp_path)
    state = torch.load(path, weights_only=True)
    key = next(k for k in state if k.endswith("value.weight"))
    state[key] = torch.zeros(1, 7)
    torch.save(state, path)
    with pytest.raises(CheckpointError, match="value.weight has shape"):
        load_checkpoint(path)


def test_missing_parameters_and_metadata_are_refused(tmp_path):
    path = _save(tmp_path)
    state = torch.load(path, weights_only=True)
    state.pop(next(iter(state)))
    torch.save(state, path)
    with pytest.raises(CheckpointError, match="do not match"):
        load_checkpoint(path)
    path.with_suffix(".json").unlink()
    with pytest.raises(CheckpointError, match="metadata"):
        load_checkpoint(path)


def test_error_message_is_one_line(tmp_path):
    path = tmp_path / "x.pt"
    path.write_bytes(b"not a checkpoint")
    path.with_suffix(".json").write_text(json.dumps({"net": PAPER_NET.to_dict()}))
    with pytest.raises(CheckpointError) as err:
        load_checkpoint(path)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("observation", ["paper", "trailblaze"])
def test_gnn_explorer_valid_actions_and_attention(tmp_path, observation):
    explorer = load_gnn_explorer(_save(tmp_path, observation))
    assert isinstance(explorer, GNNExplorer)
    env = GridExploreEnv(observation=observation)
    env.reset(seed=5)
    explorer.reset(np.random.default_rng(0))
    for _ in range(5):
        a = explorer.act(env.view())
        assert 0 <= a < 9
        assert explorer.last_probs.shape == (9,)
        assert np.isclose(explorer.last_probs.sum(), 1.0)
        assert len(explorer.last_attention) == 2
        ei, alpha = explorer.last_attention[0]
        assert ei.shape[0] == 2 and alpha.shape[0] == ei.shape[1]
        env.step(a)
    batch = explorer.act_batch([env.view(), env.view()])
    assert len(batch) == 2 and all(0 <= a < 9 for a in batch)


def test_sampling_is_seeded_and_greedy_is_the_mode(tmp_path):
    path = _save(tmp_path)
    env = GridExploreEnv()
    env.reset(seed=2)
    runs = []
    for _ in range(2):
        ex = load_gnn_explorer(path)
        ex.reset(np.random.default_rng(42))
        runs.append([ex.act(env.view()) for _ in range(30)])
    assert runs[0] == runs[1]
    greedy = load_gnn_explorer(path, greedy=True)
    a = greedy.act(env.view())
    assert a == int(np.argmax(greedy.last_probs))


@pytest.mark.parametrize("name", LEARNED)
def test_shipped_checkpoints_load(name):
    explorer = load_gnn_explorer(name)
    assert explorer.name == name
    assert shipped_checkpoint(name).with_suffix(".json").is_file()
    obs = {"sga": "trailblaze", "sga-paper": "paper", "gnn-tour": "trailblaze-v2"}[name]
    assert explorer.builder.observation == obs
    env = GridExploreEnv(observation=obs)
    env.reset(seed=0)
    assert 0 <= explorer.act(env.view()) < 9


@pytest.mark.parametrize("kind", ["metadata-json", "text"])
def test_a_file_that_is_no_checkpoint_says_so(tmp_path, kind):
    """The .json beside a checkpoint, or a text file: one line, no torch advice."""
    pt = _save(tmp_path)
    if kind == "metadata-json":
        path = pt.with_suffix(".json")
    else:
        path = tmp_path / "notes.txt"
        path.write_text("hello\n")
    with pytest.raises(CheckpointError) as err:
        load_checkpoint(path)
    msg = str(err.value)
    assert "not a Trailblaze checkpoint (expected a .pt file written by trailblaze train" in msg
    assert "\n" not in msg and "weights_only" not in msg
    if kind == "metadata-json":
        assert f"did you mean {pt}" in msg


def test_refused_pickle_gives_no_torch_advice(tmp_path):
    path = _save(tmp_path)
    torch.save({"conv": _Evil(tmp_path / "pwned")}, path)
    with pytest.raises(CheckpointError) as err:
        load_checkpoint(path)
    msg = str(err.value)
    assert "not a plain-tensor checkpoint" in msg and "would run code" in msg
    assert "weights_only" not in msg and "\n" not in msg


def test_bad_observation_in_metadata_is_refused(tmp_path):
    path = _save(tmp_path)
    meta = json.loads(path.with_suffix(".json").read_text())
    path.with_suffix(".json").write_text(json.dumps(dict(meta, observation="nope")))
    with pytest.raises(CheckpointError, match="observation must be one of paper, trailblaze"):
        load_checkpoint(path)


def test_the_shipped_names_are_the_registry_s():
    for name in LEARNED:
        assert shipped_checkpoint(name).is_file()
    assert shipped_checkpoint("runs/x/policy.pt") is None
    assert shipped_checkpoint("policy.pt") is None
