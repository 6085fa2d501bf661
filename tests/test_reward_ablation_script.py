"""scripts/reward_ablation.py: what it trains and what it refuses to reuse (no training here)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from scripts import reward_ablation as ra

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "policy" / "checkpoints" / "sga-paper.pt"


def _args(*extra: str, out: Path) -> object:
    return ra.build_parser().parse_args(["--out", str(out), *extra])


def test_train_command_carries_the_sign_reading(tmp_path: Path) -> None:
    lit = _args("--literal-potential", out=tmp_path)
    assert "--literal-potential" in ra._train_cmd("fa", tmp_path, lit)
    flipped = _args(out=tmp_path)
    assert "--literal-potential" not in ra._train_cmd("fa", tmp_path, flipped)
    cmd = ra._train_cmd("sgd", tmp_path, flipped)
    assert cmd[cmd.index("--timesteps") + 1] == "400000"  # the paper's budget by default


def test_reuse_takes_a_matching_checkpoint(tmp_path: Path) -> None:
    args = _args("--literal-potential", out=tmp_path)
    assert ra._reuse(f"sga={SHIPPED}", args) == ("sga", SHIPPED)


@pytest.mark.parametrize(("spec_reward", "extra", "field"), [
    ("sga", (), "literal_potential"),               # the shipped one is the printed sign
    ("fa", ("--literal-potential",), "reward"),     # trained on another reward
    ("sga", ("--literal-potential", "--seed", "3"), "seed"),
])
def test_reuse_refuses_a_checkpoint_trained_otherwise(tmp_path: Path, spec_reward: str,
                                                       extra: tuple[str, ...],
                                                       field: str) -> None:
    args = _args(*extra, out=tmp_path)
    with pytest.raises(ValueError, match=field):
        ra._reuse(f"{spec_reward}={SHIPPED}", args)


def test_reuse_refuses_a_shorter_training_and_bad_specs(tmp_path: Path) -> None:
    args = _args("--literal-potential", out=tmp_path)
    short = tmp_path / "short.pt"
    shutil.copyfile(SHIPPED, short)
    meta = json.loads(SHIPPED.with_suffix(".json").read_text())
    short.with_suffix(".json").write_text(json.dumps(dict(meta, timesteps=98_308)))
    with pytest.raises(ValueError, match="timesteps=98308"):
        ra._reuse(f"sga={short}", args)
    with pytest.raises(ValueError, match="REWARD one of"):
        ra._reuse("nonsense", args)
    with pytest.raises(ValueError, match="does not exist"):
        ra._reuse(f"sga={tmp_path / 'missing.pt'}", args)


def test_a_refused_reuse_exits_2_naming_the_field(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        ra.main(["--reuse", f"sga={SHIPPED}", "--out", str(tmp_path)])
    assert exit_info.value.code == 2
    assert "literal_potential=True" in capsys.readouterr().err
    assert not (tmp_path / "train").exists()  # nothing trained or copied
