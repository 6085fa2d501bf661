"""``trailblaze export`` then ``run`` / ``eval --explorer MODEL.onnx``: the exported file runs
the same episode as the shipped policy; bad input is one line and exit 2."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from trailblaze.sim.cli import main

# A few dozen decisions: a larger arena than quick's, and no early stop at its target.
LONGER = ["--locomotion", "planar", "--greedy", "--max-decisions", "36", "--set",
          "arena.size_m=[12,12]", "--set", "limits.target_coverage=1.0"]


def _one_line(capsys: pytest.CaptureFixture[str], *needles: str) -> None:
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in lines[0], lines[0]


def test_export_then_run_is_the_shipped_policy(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["-q", "export", "sga", "--out", "sga.onnx"]) == 0
    assert "sga.onnx" in capsys.readouterr().out
    runs = {}
    for explorer in ("sga.onnx", "sga"):
        assert main(["-q", "run", "quick", "--explorer", explorer, *LONGER, "--json",
                     "--summary", f"{explorer}.json", "--rrd", f"{explorer}.rrd"]) == 0
        runs[explorer] = json.loads(capsys.readouterr().out)
    onnx_run, shipped = runs["sga.onnx"], runs["sga"]
    assert len(shipped["coverage_at_decision"]) >= 24
    assert onnx_run["coverage_at_decision"] == shipped["coverage_at_decision"]
    digest = hashlib.sha256((tmp_path / "sga.onnx").read_bytes()).hexdigest()
    assert onnx_run["checkpoint"] == {"path": str(tmp_path / "sga.onnx"), "sha256": digest}
    assert onnx_run["explorer"].endswith("sga.onnx")
    # eval takes the file too, beside the shipped policy (one folder each).
    assert main(["-q", "eval", "--explorer", "sga.onnx,sga", "--episodes", "1", "--steps",
                 "40", "--greedy", "--workers", "1", "--out", "ev"]) == 0
    metrics = {n: json.loads((tmp_path / "ev" / n / "metrics.json").read_text())
               for n in ("sga.onnx", "sga")}
    assert metrics["sga.onnx"]["final_coverage_median"] == metrics["sga"]["final_coverage_median"]


@pytest.mark.parametrize("args, needles", [
    (["export", "frontier", "--out", "f.onnx"], ["EXPLORER", "frontier", "sga, sga-paper"]),
    (["export", "missing.pt", "--out", "f.onnx"], ["missing.pt", "no such checkpoint"]),
    (["export", "sga", "--out", "f.txt"], ["--out", ".onnx"]),
    (["run", "quick", "--explorer", "missing.onnx"], ["--explorer", "missing.onnx"]),
    (["run", "quick", "--explorer", "text.onnx", "--locomotion", "planar"],
     ["text.onnx", "not an ONNX file"]),
    (["eval", "--explorer", "text.onnx", "--episodes", "1"], ["--explorer", "not an ONNX file"]),
])
def test_bad_input_is_one_line(args: list[str], needles: list[str], tmp_path: Path,
                               capsys: pytest.CaptureFixture[str],
                               monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "text.onnx").write_text("not a model\n")
    assert main(args) == 2
    _one_line(capsys, *needles)
