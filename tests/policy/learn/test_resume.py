"""Training as users expect it: --resume after a stop, held-out evaluation with best.pt, SB3's
CSV and TensorBoard log, --device, --literal-potential; real PPO at tiny settings."""

from __future__ import annotations

import csv
import json

import pytest
import torch

from trailblaze.policy.learn.config import ConfigError, TrainConfig
from trailblaze.policy.learn.training import resolve_device, train
from trailblaze.policy.model.checkpoints import load_checkpoint

TINY = {"n_envs": 2, "n_steps": 32, "mini_batches": 4, "n_epochs": 2, "progress": False,
        "seed": 3}
ROLLOUT = 64


def _rows(path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _adam_steps(out) -> float:
    state = torch.load(out / "resume.pt", weights_only=True)
    return float(next(iter(state["optimizer"]["state"].values()))["step"])


def test_stopped_training_resumes_to_the_same_total(tmp_path):
    full = tmp_path / "full"
    train(TrainConfig(out=full, timesteps=3 * ROLLOUT, **TINY))
    out = tmp_path / "stopped"
    # A wall-time stop mid-rollout: the resume state is the one after the last update.
    train(TrainConfig(out=out, timesteps=3 * ROLLOUT, max_minutes=1e-9, **TINY))
    assert not (out / "resume.pt").exists()  # stopped before any update: nothing to resume
    with pytest.raises(ConfigError, match="no resume state"):
        train(TrainConfig(out=out, timesteps=3 * ROLLOUT, resume=True, **TINY))
    train(TrainConfig(out=out, timesteps=ROLLOUT, **TINY))  # one update, as if stopped there
    assert json.loads((out / "resume.json").read_text())["num_timesteps"] == ROLLOUT
    before = torch.load(out / "resume.pt", weights_only=True)
    rms_count = before["ret_rms"]["count"]
    path = train(TrainConfig(out=out, timesteps=3 * ROLLOUT, resume=True, **TINY))
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["timesteps"] == 3 * ROLLOUT and meta["resumed_from"] == ROLLOUT
    after = torch.load(out / "resume.pt", weights_only=True)
    # Optimizer, update counter and normaliser went on from where they were, not from zero:
    # Adam's step count equals the uninterrupted run's (3 updates x 2 epochs x 4 mini-batches).
    assert _adam_steps(out) == _adam_steps(full) == 3 * 2 * 4
    assert after["n_updates"] == 3 * 2 and after["updates_done"] == 3
    assert after["ret_rms"]["count"] == pytest.approx(rms_count + 2 * ROLLOUT)
    lines = (out / "progress.csv").read_text().splitlines()
    assert lines[0].startswith("timestep,") and sum(ln == lines[0] for ln in lines) == 1
    assert _rows(out / "ppo.csv")[-1]["time/total_timesteps"] == str(3 * ROLLOUT)
    # Parameters moved on from the resumed state (the updates after the resume ran).
    assert any(not torch.equal(before["policy"][k], after["policy"][k]) for k in before["policy"])


def test_resume_refuses_other_settings(tmp_path):
    train(TrainConfig(out=tmp_path, timesteps=ROLLOUT, **TINY))
    with pytest.raises(ConfigError, match="gamma is 0.9 but the stopped run") as err:
        train(TrainConfig(out=tmp_path, timesteps=2 * ROLLOUT, resume=True, gamma=0.9,
                          **TINY))
    assert "\n" not in str(err.value)


def test_held_out_eval_logs_and_keeps_best(tmp_path):
    cfg = TrainConfig(out=tmp_path, timesteps=2 * ROLLOUT, eval_every=ROLLOUT, eval_episodes=2,
                      eval_steps=40, tensorboard=True, **TINY)
    train(cfg)
    rows = _rows(tmp_path / "eval.csv")
    assert [int(r["timestep"]) for r in rows] == [ROLLOUT, 2 * ROLLOUT]
    assert all(0 < float(r["median_coverage"]) <= 1 for r in rows)
    assert all(float(r["median_steps_to_95"]) <= 40 for r in rows)
    assert rows[0]["best"] == "1"
    ac, meta = load_checkpoint(tmp_path / "best.pt")
    best = [r for r in rows if r["best"] == "1"][-1]
    assert meta["timesteps"] == int(best["timestep"])
    assert meta["eval"]["median_coverage"] == pytest.approx(float(best["median_coverage"]),
                                                            abs=1e-4)
    assert "eval/median_steps_to_95" in _rows(tmp_path / "ppo.csv")[0]
    events = list((tmp_path / "tb").glob("events.out.tfevents.*"))
    assert events and sum(e.stat().st_size for e in events) > 100
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags = set()
    for e in events:
        acc = EventAccumulator(str(e))
        acc.Reload()
        tags |= set(acc.Tags()["scalars"])
    assert {"eval/median_steps_to_95", "eval/median_coverage"} <= tags
    # A new run (no --resume) in the same directory leaves none of the older run's figures.
    train(TrainConfig(out=tmp_path, timesteps=ROLLOUT, **TINY))
    assert not any((tmp_path / n).exists() for n in ("eval.csv", "best.pt", "best.json"))
    assert not list((tmp_path / "tb").glob("events.out.tfevents.*"))
    assert [r["time/total_timesteps"] for r in _rows(tmp_path / "ppo.csv")] == [str(ROLLOUT)]


def test_held_out_seeds_must_not_overlap_training():
    with pytest.raises(ConfigError, match="overlap the training worlds"):
        TrainConfig(eval_every=1000, eval_seed=50).validate()
    TrainConfig(eval_every=1000).validate()


def test_device_recorded_and_cuda_checked(tmp_path):
    path = train(TrainConfig(out=tmp_path, timesteps=ROLLOUT, device="auto",
                             literal_potential=True, **TINY))
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["device"] == ("cuda" if torch.cuda.is_available() else "cpu")
    assert meta["literal_potential"] is True and meta["train"]["literal_potential"] is True
    if not torch.cuda.is_available():
        with pytest.raises(ConfigError, match="no CUDA device"):
            resolve_device(TrainConfig(device="cuda"))


@pytest.mark.parametrize("how", ["SIGINT", "SIGKILL"])
def test_interrupted_or_killed_training_resumes(tmp_path, how):
    """``trailblaze train`` stopped by Ctrl-C (SIGINT: it saves policy.pt, marked interrupted)
    or killed (SIGKILL: nothing saved at the stop) after its first updates continues with
    --resume from the state after the last update."""
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "killed"
    argv = [sys.executable, "-m", "trailblaze", "train", "--reward", "sga", "--out", str(out),
            "--n-envs", "2", "--n-steps", "32", "--mini-batches", "4", "--epochs", "2",
            "--seed", "3", "--timesteps", "100000", "--no-progress"]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and proc.poll() is None:
            meta = out / "resume.json"
            if meta.is_file() and json.loads(meta.read_text())["num_timesteps"] >= 2 * ROLLOUT:
                break
            time.sleep(0.2)
        proc.send_signal(getattr(signal, how))
        code = proc.wait(timeout=120)
    finally:
        proc.kill()
        proc.wait()
    if how == "SIGINT":
        assert code == 0
        assert json.loads((out / "policy.json").read_text())["interrupted"] is True
    else:
        assert code == -signal.SIGKILL and not (out / "policy.pt").exists()
    stopped = json.loads((out / "resume.json").read_text())["num_timesteps"]
    assert stopped >= 2 * ROLLOUT and stopped % ROLLOUT == 0
    path = train(TrainConfig(out=out, timesteps=stopped + ROLLOUT, resume=True, **TINY))
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["resumed_from"] == stopped and meta["timesteps"] == stopped + ROLLOUT
    assert _adam_steps(out) == (stopped // ROLLOUT + 1) * 2 * 4


def test_init_from_starts_ppo_at_a_checkpoint(tmp_path) -> None:
    """--init-from: PPO starts from the checkpoint's weights (an update with a vanishing
    learning rate leaves them there; a fresh start does not have them); a checkpoint of
    another observation, or none, is a ConfigError naming the field before anything is
    written."""
    first = train(TrainConfig(out=tmp_path / "a", timesteps=ROLLOUT, **TINY))
    want, _ = load_checkpoint(first)
    cont = train(TrainConfig(out=tmp_path / "b", timesteps=ROLLOUT, init_from=str(first),
                             learning_rate=1e-12, **{**TINY, "seed": 4}))
    fresh = train(TrainConfig(out=tmp_path / "c", timesteps=ROLLOUT, learning_rate=1e-12,
                              **{**TINY, "seed": 4}))
    got, meta = load_checkpoint(cont)
    new, _ = load_checkpoint(fresh)
    w, g, n = want.state_dict(), got.state_dict(), new.state_dict()
    assert all(torch.allclose(w[k], g[k], atol=1e-6) for k in w)
    assert not all(torch.allclose(w[k], n[k], atol=1e-6) for k in w)
    assert json.loads(cont.with_suffix(".json").read_text())["train"]["init_from"] == str(first)
    with pytest.raises(ConfigError, match="init_from was trained with observation 'paper'"):
        train(TrainConfig(out=tmp_path / "d", observation="trailblaze", init_from=str(first),
                          **TINY))
    with pytest.raises(ConfigError, match="init_from: .*no such checkpoint"):
        train(TrainConfig(out=tmp_path / "e", init_from=str(tmp_path / "none.pt"), **TINY))
    assert not (tmp_path / "d").exists() and not (tmp_path / "e").exists()
