"""``trailblaze train --worlds``: PPO on generated floor plans or a folder of maps, the same
worlds ``eval --worlds`` takes; real PPO at tiny settings."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from trailblaze.policy.gridworld.env import GridExploreEnv
from trailblaze.policy.learn.config import TrainConfig
from trailblaze.policy.learn.vec_env import env_config
from trailblaze.sim.cli import main
from trailblaze.sim.cli.learning.train import register_worlds

TINY = ["--n-envs", "2", "--n-steps", "32", "--mini-batches", "4", "--epochs", "1",
        "--timesteps", "64", "--max-frontiers", "32", "--no-progress", "--seed", "3"]


def test_train_on_indoor_floor_plans(tmp_path: Path) -> None:
    out = tmp_path / "indoor"
    assert main(["train", "--reward", "sga", "--worlds", "indoor", "--world-rows", "16",
                 "--world-cols", "24", "--out", str(out), *TINY]) == 0
    meta = json.loads((out / "policy.json").read_text())
    assert meta["train"]["worlds"] == "indoor" and meta["train"]["world_rows"] == 16
    assert (out / "policy.pt").is_file()
    # the envs it trained in draw buildings: outer walls all round, a corridor of free cells
    cfg = TrainConfig(worlds="indoor", world_rows=16, world_cols=24, out=out)
    register_worlds(cfg)
    env = GridExploreEnv(env_config(cfg))
    env.reset(seed=5)
    occ = env.world.occupied
    assert occ.shape == (16, 24)
    assert occ[0].all() and occ[-1].all() and occ[:, 0].all() and occ[:, -1].all()
    assert any(r[1:-1].all() for r in ~occ[1:-1])  # a row free from wall to wall: the corridor
    env.reset(seed=6)
    assert not np.array_equal(env.world.occupied, occ)  # another plan per episode


def _map_folder(path: Path) -> Path:
    path.mkdir()
    img = np.full((40, 40), 254, dtype=np.uint8)  # 10 x 10 m at 0.25 m pixels
    img[:2], img[-2:], img[:, :2], img[:, -2:] = 0, 0, 0, 0
    img[18:22, 0:28] = 0  # a wall from the west, open at the east
    (path / "plan.pgm").write_bytes(b"P5\n40 40\n255\n" + img.tobytes())
    (path / "plan.yaml").write_text(
        "image: plan.pgm\nresolution: 0.25\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n", encoding="utf-8")
    return path


def test_train_on_a_folder_of_maps(tmp_path: Path) -> None:
    maps = _map_folder(tmp_path / "maps")
    out = tmp_path / "maps_run"
    assert main(["train", "--reward", "sga", "--worlds", str(maps), "--out", str(out),
                 *TINY]) == 0
    assert (out / "policy.pt").is_file()


def test_bad_worlds_exit_2(tmp_path: Path, one_line) -> None:
    assert main(["train", "--reward", "sga", "--worlds", str(tmp_path / "none"), "--out",
                 str(tmp_path / "o"), *TINY]) == 2
    one_line("--worlds", "forest, indoor or a folder")
    assert main(["train", "--reward", "sga", "--worlds", "indoor", "--world-rows", "5",
                 "--out", str(tmp_path / "o"), *TINY]) == 2
    one_line("--world-rows", "too small")
