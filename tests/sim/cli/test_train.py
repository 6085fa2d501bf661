"""``trailblaze train``: options generated from ``TrainConfig``, errors name the options."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import pytest

from trailblaze.policy.learn.config import ConfigError, TrainConfig
from trailblaze.sim.cli import main
from trailblaze.sim.cli.learning.train import (
    ALIASES,
    add_arguments,
    checked_config,
    config_from_args,
    field_docs,
    option,
)
from trailblaze.sim.errors import InputError

BASE = ["--reward", "sga", "--out", "x"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="trailblaze train")
    add_arguments(p)
    return p


def test_every_field_has_a_docstring_and_an_option_with_its_help(capsys):
    docs = field_docs(TrainConfig)
    names = [f.name for f in dataclasses.fields(TrainConfig)]
    assert set(docs) == set(names)
    with pytest.raises(SystemExit) as exit_:
        main(["train", "--help"])
    assert exit_.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    for name in names:
        assert option(name) in text, name
        assert docs[name] in text, name
    assert text.rstrip().split("examples:")[-1].strip().startswith("trailblaze train")


def test_defaults_are_the_config_s_and_every_field_is_reachable():
    assert config_from_args(_parser().parse_args(BASE)) == TrainConfig(reward="sga", out=Path("x"))
    argv = BASE + [
        "--observation", "trailblaze", "--timesteps", "99", "--seed", "7", "--n-envs", "2",
        "--n-steps", "16", "--mini-batches", "2", "--n-epochs", "3", "--learning-rate", "1e-3",
        "--gamma", "0.9", "--gae-lambda", "0.8", "--clip-range", "0.1", "--ent-coef", "0.01",
        "--vf-coef", "0.5", "--max-grad-norm", "1.5", "--no-normalize-reward",
        "--vec-env", "subproc", "--threads", "2", "--imitation-steps", "10",
        "--imitation-epochs", "2", "--critic-warmup", "1", "--init-from", "c.pt",
        "--max-frontiers", "64", "--worlds", "indoor", "--world-rows", "24", "--world-cols", "30",
        "--max-minutes", "1.5", "--save-every", "32", "--no-progress", "--resume",
        "--literal-potential", "--device", "cpu", "--tensorboard", "--eval-every", "64",
        "--eval-episodes", "3", "--eval-seed", "5000", "--eval-steps", "200", "--no-eval-greedy",
        "--extra", "note=hi", "--extra", "n=3", "--target-coverage", "0.95",
    ]
    cfg = config_from_args(_parser().parse_args(argv))
    changed = {f.name for f in dataclasses.fields(TrainConfig)
               if getattr(cfg, f.name) != f.default and f.name != "reward"}
    assert changed == {f.name for f in dataclasses.fields(TrainConfig)} - {"reward"}
    assert cfg.extra == {"note": "hi", "n": 3} and cfg.gamma == 0.9 and not cfg.progress
    cfg.validate()


def test_older_spellings_still_work():
    assert set(ALIASES) == {"n_epochs", "learning_rate"}
    cfg = config_from_args(_parser().parse_args(BASE + ["--epochs", "4", "--lr", "0.01"]))
    assert (cfg.n_epochs, cfg.learning_rate) == (4, 0.01)


def test_config_errors_name_fields_the_command_names_options():
    with pytest.raises(ConfigError) as err:
        TrainConfig(n_steps=100, n_envs=4).validate()
    assert err.value.fields == ("n_steps", "n_envs", "mini_batches")
    assert "n_steps x n_envs = 400" in str(err.value)
    with pytest.raises(InputError) as bad:
        checked_config(_parser().parse_args(BASE + ["--n-steps", "100"]))
    assert str(bad.value) == ("--n-steps x --n-envs = 400 steps per rollout is not divisible "
                              "by --mini-batches = 64")


@pytest.mark.parametrize(("argv", "expected"), [
    (["--n-steps", "100"], "--n-steps x --n-envs = 400"),
    (["--gamma", "1.5"], "--gamma must be in [0, 1]; got 1.5"),
    (["--n-envs", "0"], "--n-envs must be >= 1; got 0"),
    (["--imitation-steps", "5", "--imitation-epochs", "0"],
     "--imitation-epochs must be >= 1 when --imitation-steps > 0"),
    (["--lr", "0"], "--learning-rate must be > 0; got 0.0"),
    (["--eval-every", "100", "--eval-seed", "10"],
     "--eval-seed: held-out seeds 10..14 overlap the training worlds' seeds 0..396 (from "
     "--seed); use --eval-seed >= 396"),
    (["--eval-every", "100", "--eval-episodes", "0"], "--eval-episodes must be >= 1; got 0"),
])
def test_bad_settings_are_one_line_on_stderr_exit_2(argv, expected, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["train", "--reward", "sga", "--out", str(out), *argv]) == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("trailblaze train: error: "), cap.err
    assert expected in lines[0] and "n_steps" not in lines[0]
    assert cap.out == "" and not out.exists()


def test_out_that_is_a_file_is_input_error(tmp_path, capsys):
    f = tmp_path / "f"
    f.write_text("")
    assert main(["train", "--reward", "sga", "--out", str(f)]) == 2
    assert "--out" in capsys.readouterr().err


def test_unknown_choice_and_bad_extra_are_usage_errors(capsys):
    for argv in (["--reward", "nope", "--out", "x"], BASE + ["--extra", "novalue"]):
        with pytest.raises(SystemExit) as exit_:
            main(["train", *argv])
        assert exit_.value.code == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_docs_list_every_option_as_generated():
    from trailblaze.sim.cli.learning.train import options_table

    doc = (Path(__file__).resolve().parents[3] / "docs" / "TRAINING.md").read_text()
    table = doc.split("<!-- options:begin -->\n")[1].split("<!-- options:end -->")[0]
    assert table == options_table()


TINY_ARGS = ["--n-envs", "2", "--n-steps", "32", "--mini-batches", "4", "--epochs", "1",
             "--timesteps", "64", "--no-progress"]


def test_resume_without_state_and_cuda_without_gpu_are_one_line(one_line, tmp_path, capsys):
    out = tmp_path / "empty"
    assert main(["train", "--reward", "sga", "--out", str(out), "--resume", *TINY_ARGS]) == 2
    one_line("--resume: no resume state in", "resume.pt")
    import torch

    if not torch.cuda.is_available():
        assert main(["train", "--reward", "sga", "--out", str(out), "--device", "cuda",
                     *TINY_ARGS]) == 2
        one_line("--device cuda: torch sees no CUDA device here", "--device cpu or auto")


def test_tensorboard_asked_for_without_the_package_is_one_line(tmp_path):
    """A real interpreter in which ``import tensorboard`` fails, as where it is not installed:
    asked for, one line and exit 2; not asked for, training runs."""
    import subprocess
    import sys

    code = ("import sys; sys.modules['tensorboard'] = None; from trailblaze.sim.cli import "
            "main; sys.exit(main(sys.argv[1:]))")
    base = [sys.executable, "-c", code, "train", "--reward", "sga", *TINY_ARGS]
    bad = subprocess.run([*base, "--out", str(tmp_path / "a"), "--tensorboard"],
                         capture_output=True, text=True, timeout=300)
    lines = [ln for ln in bad.stderr.splitlines() if ln.strip()]
    assert bad.returncode == 2 and len(lines) == 1, bad.stderr
    assert "--tensorboard needs the tensorboard package: pip install" in lines[0]
    assert not (tmp_path / "a").exists()
    ok = subprocess.run([*base, "--out", str(tmp_path / "b")], capture_output=True, text=True,
                        timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "b" / "ppo.csv").is_file() and not (tmp_path / "b" / "tb").exists()
