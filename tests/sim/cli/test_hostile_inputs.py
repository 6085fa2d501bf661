"""Hostile and broken inputs end with exit 2 (input) or a clean run status: one line, no traceback.

Every case goes through the real command line (``trailblaze.sim.cli.main``). ``N_CASES`` counts the
inputs tried here (docs/RELIABILITY.md adds the fuzzers' examples).
"""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from trailblaze.resources import SCENARIOS_DIR
from trailblaze.sim.cli import main

ROOT = Path(__file__).resolve().parents[3]
QUICK = SCENARIOS_DIR / "quick.yaml"
RERUN = Path(sys.executable).parent / "rerun"
OK = """\
name: ok
arena: {size_m: [6.0, 6.0]}
explorer: {name: frontier}
locomotion: planar
limits: {max_decisions: 2}
"""
# A ring of boxes around cell (1, 1) (centre (1.5, 1.5) m): the start is boxed in.
RING = """\
name: ring
arena:
  size_m: [8.0, 8.0]
  obstacles:
    explicit:
      - {shape: box, center_m: [1.5, 0.5], half_extent_m: [1.4, 0.4]}
      - {shape: box, center_m: [1.5, 2.5], half_extent_m: [1.4, 0.4]}
      - {shape: box, center_m: [0.5, 1.5], half_extent_m: [0.4, 0.4]}
      - {shape: box, center_m: [2.5, 1.5], half_extent_m: [0.4, 0.4]}
start: [1, 1]
explorer: {name: frontier}
"""
BOMB = "name: bomb\n" + "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 10)}]\n" for k in range(1, 9))
"""Ten to the ninth strings through aliases ("billion laughs")."""

# (case id, scenario text, substring the one-line message must contain)
SCENARIOS: list[tuple[str, str | bytes, str]] = [
    ("malformed", "name: [unclosed\nseed: 1", "malformed YAML"),
    ("tab-indent", "name: x\narena:\n\tsize_m: [4, 4]\n", "malformed YAML"),
    ("binary", b"\x00\xff\xfe\x80garbage", "cannot read"),
    ("empty", "", "mapping"),
    ("top-list", "- name: x\n", "mapping"),
    ("top-scalar", "42\n", "mapping"),
    ("deep-nesting", "name: x\narena: " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply"),
    ("alias-bomb", BOMB, "aliases"),
    ("no-name", "seed: 3\n", "name"),
    ("bad-name", "name: ../../etc\n", "name"),
    ("seed-string", OK + "seed: zero\n", "seed"),
    ("seed-negative", OK + "seed: -1\n", "seed"),
    ("seed-huge", OK + "seed: 100000000000000000000000\n", "seed"),
    ("seed-float", OK + "seed: 1.5\n", "seed"),
    ("seed-bool", OK + "seed: true\n", "seed"),
    ("size-string", OK.replace("[6.0, 6.0]", "big"), "arena.size_m"),
    ("size-one", OK.replace("[6.0, 6.0]", "[6.0]"), "arena.size_m"),
    ("size-negative", OK.replace("[6.0, 6.0]", "[-6.0, 6.0]"), "arena.size_m"),
    ("size-nan", OK.replace("[6.0, 6.0]", "[.nan, 6.0]"), "arena.size_m"),
    ("size-inf", OK.replace("[6.0, 6.0]", "[.inf, 6.0]"), "arena.size_m"),
    ("size-fraction", OK.replace("[6.0, 6.0]", "[6.5, 6.0]"), "whole number"),
    ("size-huge", OK.replace("[6.0, 6.0]", "[100000.0, 100000.0]"), "at most"),
    ("cell-zero", OK.replace("size_m: [6.0, 6.0]", "size_m: [6.0, 6.0], cell_size_m: 0"),
     "cell_size_m"),
    ("range-vs-cell", OK.replace("size_m: [6.0, 6.0]", "size_m: [2.0, 2.0], cell_size_m: 0.002")
     + "robot: {lidar: {range_m: 50.0}}\n", "robot.lidar.range_m"),
    ("beams-zero", OK + "robot: {lidar: {beams: 0}}\n", "robot.lidar.beams"),
    ("beams-huge", OK + "robot: {lidar: {beams: 10000000}}\n", "robot.lidar.beams"),
    ("range-zero", OK + "robot: {lidar: {range_m: 0}}\n", "robot.lidar.range_m"),
    ("robot-model", OK + "robot: {model: spot}\n", "robot.model"),
    ("target-high", OK.replace("max_decisions: 2", "max_decisions: 2, target_coverage: 1.5"),
     "target_coverage"),
    ("decisions-zero", OK.replace("max_decisions: 2", "max_decisions: 0"), "max_decisions"),
    ("decisions-float", OK.replace("max_decisions: 2", "max_decisions: 2.5"), "max_decisions"),
    ("unknown-top", OK + "speed: 3\n", "unknown key"),
    ("unknown-nested", OK.replace("size_m: [6.0, 6.0]", "size_m: [6.0, 6.0], colour: red"),
     "unknown key"),
    ("explorer-name", OK.replace("name: frontier", "name: oracle"), "explorer.name"),
    ("locomotion", OK.replace("planar", "flying"), "locomotion"),
    ("greedy-string", OK.replace("{name: frontier}", "{name: frontier, greedy: maybe}"),
     "greedy"),
    ("checkpoint-baseline", OK.replace("{name: frontier}", "{name: frontier, checkpoint: a.pt}"),
     "checkpoint"),
    ("cylinders-negative", OK.replace("size_m: [6.0, 6.0]", "size_m: [6.0, 6.0], obstacles: "
                                      "{cylinders: {count: -3}}"), "cylinders.count"),
    ("radius-inverted", OK.replace("size_m: [6.0, 6.0]", "size_m: [6.0, 6.0], obstacles: "
                                   "{cylinders: {count: 3, radius_m: [2.0, 1.0]}}"), "radius_m"),
    ("overfull", OK.replace("size_m: [6.0, 6.0]", "size_m: [6.0, 6.0], obstacles: "
                            "{cylinders: {count: 10000, radius_m: [3.0, 3.0]}}"), "obstacles"),
    ("explicit-outside", OK.replace("size_m: [6.0, 6.0]", "size_m: [6.0, 6.0], obstacles: "
                                    "{explicit: [{shape: cylinder, center_m: [60.0, 1.0], "
                                    "radius_m: 1.0}]}"), "outside"),
    ("explicit-box-radius", OK.replace("size_m: [6.0, 6.0]", "size_m: [6.0, 6.0], obstacles: "
                                       "{explicit: [{shape: box, center_m: [1.0, 1.0], "
                                       "radius_m: 1.0}]}"), "half_extent_m"),
    ("start-outside", OK + "start: [40, 2]\n", "start"),
    ("start-word", OK + "start: anywhere\n", "start"),
    ("start-inside-obstacle", RING.replace("start: [1, 1]", "start: [0, 0]"), "inside an obstacle"),
    ("start-boxed-in", RING, "boxed in"),
    ("rate-zero", OK + "recording: {body_pose_rate_hz: 0}\n", "body_pose_rate_hz"),
    ("timeout-negative", OK.replace("max_decisions: 2", "max_decisions: 2, move_timeout_s: -1"),
     "move_timeout_s"),
]
OPTIONS: list[tuple[str, list[str], str]] = [
    ("seed-option", ["--seed", "-4"], "--seed"),
    ("explorer-option", ["--explorer", "oracle"], "--explorer"),
    ("decisions-option", ["--max-decisions", "0"], "--max-decisions"),
    ("locomotion-option", ["--locomotion", "hover"], "--locomotion"),
]
CHECKPOINTS = ("missing", "no-metadata", "bad-metadata", "empty", "random-bytes", "truncated",
               "not-a-dict", "wrong-names", "wrong-shape", "pickle-torch", "pickle-plain")
N_CASES = len(SCENARIOS) + len(OPTIONS) + 2 + len(CHECKPOINTS) + 2 + 2
"""Scenario files, options, missing file + directory, checkpoints, divergence x 2, sweep x 2."""


def _one_line_error(capsys: pytest.CaptureFixture[str], *needles: str) -> str:
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err and lines[0].startswith("trailblaze ")
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


def _run(tmp_path: Path, scenario: Path, *extra: str) -> int:
    return main(["run", str(scenario), "--rrd", str(tmp_path / "out" / "r.rrd"), "--summary",
                 str(tmp_path / "out" / "s.json"), "--no-progress", *extra])


def _nothing_written(tmp_path: Path) -> None:
    assert not (tmp_path / "out").exists(), "bad input must write nothing"


@pytest.mark.parametrize(("text", "needle"), [c[1:] for c in SCENARIOS],
                         ids=[c[0] for c in SCENARIOS])
def test_bad_scenario_is_exit_2(text: str | bytes, needle: str, tmp_path: Path,
                                capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "s.yaml"
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text)
    assert _run(tmp_path, p) == 2
    _one_line_error(capsys, str(p), needle)
    _nothing_written(tmp_path)


@pytest.mark.parametrize(("args", "needle"), [c[1:] for c in OPTIONS], ids=[c[0] for c in OPTIONS])
def test_bad_option_is_exit_2(args: list[str], needle: str, tmp_path: Path,
                              capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "ok.yaml"
    p.write_text(OK)
    try:
        code = _run(tmp_path, p, *args)
    except SystemExit as exit_:  # argparse rejects a bad choice itself, also one line
        code = int(exit_.code or 0)
    assert code == 2
    _one_line_error(capsys, needle)
    _nothing_written(tmp_path)


def test_missing_and_directory_scenario(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(tmp_path, tmp_path / "nope.yaml") == 2
    _one_line_error(capsys, "no such file")
    assert _run(tmp_path, tmp_path) == 2
    _one_line_error(capsys, "cannot read")
    _nothing_written(tmp_path)


class _Payload:
    """Unpickling this runs a shell command (what a malicious checkpoint would do)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple:
        return (os.system, (f"touch {self.marker}",))


def _checkpoint(kind: str, tmp_path: Path, marker: Path) -> Path:
    torch = pytest.importorskip("torch")
    from trailblaze.policy.model.networks import ActorCritic, NetConfig

    pt = tmp_path / f"{kind}.pt"
    meta = pt.with_suffix(".json")
    meta.write_text(json.dumps({"net": NetConfig().to_dict()}))
    state = ActorCritic(NetConfig()).state_dict()
    if kind == "missing":
        meta.unlink()
    elif kind == "no-metadata":
        torch.save(state, pt)
        meta.unlink()
    elif kind == "bad-metadata":
        torch.save(state, pt)
        meta.write_text("{not json")
    elif kind == "empty":
        pt.write_bytes(b"")
    elif kind == "random-bytes":
        pt.write_bytes(np.random.default_rng(0).bytes(4096))
    elif kind == "truncated":
        torch.save(state, pt)
        pt.write_bytes(pt.read_bytes()[: pt.stat().st_size // 2])
    elif kind == "not-a-dict":
        torch.save([torch.zeros(3)], pt)
    elif kind == "wrong-names":
        torch.save({"w": torch.zeros(3)}, pt)
    elif kind == "wrong-shape":
        k = next(iter(state))
        torch.save({**state, k: torch.zeros(7, 7, 7)}, pt)
    elif kind == "pickle-torch":
        torch.save({"w": _Payload(marker)}, pt)
    elif kind == "pickle-plain":
        pt.write_bytes(pickle.dumps(_Payload(marker)))
    return pt


@pytest.mark.parametrize("kind", CHECKPOINTS)
def test_bad_checkpoint_is_exit_2(kind: str, tmp_path: Path,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    marker = tmp_path / "pwned"
    pt = _checkpoint(kind, tmp_path, marker)
    p = tmp_path / "gnn.yaml"
    p.write_text(OK.replace("{name: frontier}", f"{{name: sga, checkpoint: {pt.name}}}"))
    assert _run(tmp_path, p) == 2
    _one_line_error(capsys, "explorer")
    assert not marker.exists(), "loading a checkpoint ran code"
    _nothing_written(tmp_path)
    if kind.startswith("pickle"):  # the payload is real: an unsafe load would have run it
        import torch

        torch.load(pt, weights_only=False) if kind == "pickle-torch" else pickle.loads(
            pt.read_bytes())
        assert marker.exists()


@pytest.mark.parametrize("mode", ["planar", "legged"])
def test_diverging_physics_ends_clean(mode: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    """A huge velocity kicked into the robot mid-run: status fell (physics diverged), exit 1."""
    import trailblaze.sim.go1.stack
    from trailblaze.sim.recording.writer import read_summary

    class Kicked(trailblaze.sim.go1.stack.Walker):
        def walk_to(self, *a, **kw):  # type: ignore[no-untyped-def]
            self.data.qvel[:] = 1e30
            return super().walk_to(*a, **kw)

    monkeypatch.setattr(trailblaze.sim.go1.stack, "Walker", Kicked)  # what make_walker builds
    p = tmp_path / "ok.yaml"
    p.write_text(OK.replace("planar", mode))
    rrd, out = tmp_path / "d.rrd", tmp_path / "d.json"
    code = main(["run", str(p), "--rrd", str(rrd), "--summary", str(out), "--no-progress"])
    err = capsys.readouterr().err
    s = json.loads(out.read_text())
    assert code == 1, err
    assert s["status"] == "fell" and "diverged" in s["reason"], s["reason"]
    assert "Traceback" not in err and err.splitlines()[0].startswith("fell:")
    assert all(np.isfinite([s["coverage"], s["sim_time_s"], s["distance_m"]]))
    verify = subprocess.run([str(RERUN), "rrd", "verify", str(rrd)], capture_output=True,
                            text=True, timeout=60)
    assert verify.returncode == 0, verify.stdout + verify.stderr
    assert read_summary(rrd) == s


def test_sweep_with_broken_inputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A malformed file stops a sweep before it starts (exit 2); a run that cannot start
    (boxed-in start) is one error row while the others complete."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [x")
    good = tmp_path / "ok.yaml"
    good.write_text(OK)
    out = tmp_path / "sw"
    assert main(["sweep", str(good), str(bad), "--seeds", "0:1", "--out", str(out),
                 "--no-progress"]) == 2
    _one_line_error(capsys, "malformed YAML")
    assert not out.exists()
    ring = tmp_path / "ring.yaml"
    ring.write_text(RING.replace("explorer: {name: frontier}",
                                 "explorer: {name: frontier}\nlimits: {max_decisions: 2}\n"
                                 "locomotion: planar"))
    assert main(["sweep", str(good), str(ring), "--seeds", "0:1", "--out", str(out),
                 "--workers", "2", "--no-progress"]) == 1
    capsys.readouterr()
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 3 and rows[1].startswith(("ok,0,budget_spent", "ok,0,target_reached"))
    assert rows[2].startswith("ring,0,error") and "boxed in" in rows[2]
