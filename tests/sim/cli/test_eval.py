"""``trailblaze eval``: a tiny grid-world evaluation end to end, and its bad-input errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from trailblaze.sim.cli import main

TINY = ["eval", "--explorer", "frontier", "--episodes", "3", "--steps", "2500", "--size", "10",
        "10", "--obstacles", "3", "--lidar-range", "3", "--seed", "7", "--workers", "1", "--quiet"]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("eval")
    rc = main([*TINY, "--out", str(out)])
    return rc, out


def test_tiny_eval_writes_design_metrics(tiny_run) -> None:
    rc, out = tiny_run
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["explorer"] == "frontier"
    assert m["episodes"] == 3 and m["seed"] == 7
    assert m["size"] == [10, 10] and m["obstacles"] == 3
    assert set(m["steps_to_coverage"]) == {"0.8", "0.9", "0.95"}
    for q in m["steps_to_coverage"].values():
        assert set(q) >= {"median", "q1", "q3", "never"}
        assert isinstance(q["never"], int) and 0 <= q["never"] <= 3
        vals = [q[k] for k in ("q1", "median", "q3") if q[k] is not None]
        assert vals == sorted(vals) and all(1 <= v <= 2500 for v in vals)
    assert set(m["coverage_at_step"]) == {"250", "500", "1000", "2500"}
    assert all(0.0 <= v <= 1.0 for v in m["coverage_at_step"].values())
    cs = [m["coverage_at_step"][k] for k in ("250", "500", "1000", "2500")]
    assert cs == sorted(cs)  # coverage never decreases
    ir = m["intervention_rate"]
    assert set(ir) >= {"median", "q1", "q3"}
    assert ir["median"] == 0.0  # the frontier explorer only proposes feasible moves
    for name in ("coverage.png", "coverage_box.png", "interventions_box.png", "fig_sim.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 1000, name


def test_metrics_agree_with_the_saved_curves(tiny_run) -> None:
    _, out = tiny_run
    m = json.loads((out / "metrics.json").read_text())
    ep = np.load(out / "episodes.npz")
    cov = ep["coverage"]
    assert cov.shape == (3, 2500)
    assert ep["seeds"].tolist() == [7, 8, 9]
    assert np.all(np.diff(cov, axis=1) >= 0)
    for level, q in m["steps_to_coverage"].items():
        hit = cov >= float(level) - 1e-6  # float32 curves
        steps = [int(np.argmax(h)) + 1 if h.any() else None for h in hit]
        assert q["never"] == steps.count(None)
        if q["never"] == 0:
            assert q["median"] == sorted(steps)[1]
    assert m["coverage_at_step"]["1000"] == pytest.approx(float(np.median(cov[:, 999])), abs=1e-6)


def test_same_seed_same_metrics(tmp_path) -> None:
    args = ["eval", "--explorer", "random", "--episodes", "2", "--steps", "300", "--size", "10",
            "10", "--obstacles", "3", "--seed", "3", "--workers", "1", "--quiet", "--out"]
    assert main([*args, str(tmp_path / "a")]) == 0
    assert main([*args, str(tmp_path / "b")]) == 0
    a = json.loads((tmp_path / "a" / "metrics.json").read_text())
    b = json.loads((tmp_path / "b" / "metrics.json").read_text())
    # The docs/DESIGN.md keys are always there; report steps past --steps are null.
    assert set(a["coverage_at_step"]) == {"250", "500", "1000", "2500"}
    assert a["coverage_at_step"]["250"] is not None
    assert a["coverage_at_step"]["500"] is None and a["coverage_at_step"]["2500"] is None
    for key in ("steps_to_coverage", "coverage_at_step", "intervention_rate"):
        assert a[key] == b[key]
    ca = np.load(tmp_path / "a" / "episodes.npz")["coverage"]
    assert np.array_equal(ca, np.load(tmp_path / "b" / "episodes.npz")["coverage"])


@pytest.mark.parametrize(
    "args, option",
    [
        (["--explorer", "nosuch"], "--explorer"),
        (["--obstacles", "5000", "--size", "10", "10"], "--obstacles"),
        (["--size", "0", "5"], "--size"),
        (["--lidar-range", "-1"], "--lidar-range"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, option, tmp_path, capsys) -> None:
    rc = main(["eval", "--episodes", "1", "--steps", "5", "--workers", "1", "--quiet",
               "--out", str(tmp_path), *args])
    err = capsys.readouterr().err
    assert rc == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert option in lines[0]
    assert "Traceback" not in err
    assert not (tmp_path / "metrics.json").exists()
