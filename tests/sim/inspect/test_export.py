"""Tables out of a recording alone (``trailblaze.sim.inspect.tables``, ``events``): row counts and
values agree with the run's summary; the events log holds every collision, timeout and fall."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from trailblaze.resources import SCENARIOS_DIR
from trailblaze.sim.episode.runner import MAX_EVENTS, run_scenario
from trailblaze.sim.inspect.tables import decision_table, export, load, trajectory_table
from trailblaze.sim.recording.events import event_table

QUICK = SCENARIOS_DIR / "quick.yaml"
ROUGH = {"robot.footprint_m": [0.05, 0.05], "arena.obstacles.cylinders.count": 12,
         "arena.obstacles.cylinders.snap_to_cells": False,
         "arena.obstacles.boxes.snap_to_cells": False,
         "arena.obstacles.cylinders.radius_m": [0.15, 0.25], "limits.move_timeout_s": 3.0}
"""A legged run that goes wrong in every way: the filter thinks a 10 cm body fits anywhere, the
obstacles sit off the cells, the moves have little time (seed 4: collisions, timeouts, a fall)."""


def record(tmp: Path, name: str, s: object) -> tuple[Path, dict]:
    rrd = tmp / f"{name}.rrd"
    res = run_scenario(s, scenario_path=QUICK, rrd_path=rrd, handle_signals=False)
    return rrd, res.summary


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, dict]]:
    from trailblaze.sim.scenario.loading import load_scenario, override

    tmp = tmp_path_factory.mktemp("rec")
    base = load_scenario(QUICK)
    planar = override(base, {"explorer.name": "frontier", "locomotion": "planar", "seed": 3,
                             "limits.max_decisions": 8})
    rough = override(base, {"explorer.name": "random", "locomotion": "legged", "seed": 4,
                            "limits.max_decisions": 12, **ROUGH})
    return {"planar": record(tmp, "planar", planar), "rough": record(tmp, "rough", rough)}


@pytest.mark.parametrize("name", ["planar", "rough"])
def test_tables_agree_with_the_summary(runs: dict, name: str, tmp_path: Path) -> None:
    rrd, s = runs[name]
    rec = load(rrd)
    assert rec.summary == s and rec.truncated is None
    d = decision_table(rec)
    assert len(d["decision"]) == s["decisions"] > 0
    assert d["decision"] == list(range(1, s["decisions"] + 1))
    assert d["coverage"] == s["coverage_at_decision"]
    assert sum(d["intervened"]) == s["interventions"]
    assert (d["cell_i"][0], d["cell_j"][0]) == tuple(s["start_cell"])
    assert np.all(np.diff(d["sim_time_s"]) > 0)
    scanned = d["frontiers"][:-1] if s["status"] == "fell" else d["frontiers"]  # no scan after
    assert all(isinstance(f, int) for f in scanned)
    ev, source = event_table(rec)
    assert source == "recording"
    kinds = ev["kind"]
    falls = int(s["status"] == "fell")
    assert len(kinds) == s["collisions"] + falls + s["move_timeouts"]
    assert (kinds.count("collision"), kinds.count("fall"), kinds.count("timeout")) == (
        s["collisions"], falls, s["move_timeouts"])
    # The summary lists at most MAX_EVENTS collisions; the recording's log is the same, uncapped.
    listed = s["collision_events"]
    assert len(listed) == min(s["collisions"], MAX_EVENTS)
    coll = [k for k, kind in enumerate(kinds) if kind == "collision"]
    assert [ev["sim_time_s"][k] for k in coll][:len(listed)] == pytest.approx(
        [e["time_s"] for e in listed])
    assert [ev["body"][k] for k in coll][:len(listed)] == [e["body"] for e in listed]
    assert all(0 <= n <= s["decisions"] for n in ev["decision"])
    t = trajectory_table(rec)
    assert len(t["x"]) > 10 and np.all(np.diff(t["sim_time_s"]) > 0)
    w, h = s["scenario_effective"]["arena"]["size_m"]
    assert 0 < min(t["x"]) and max(t["x"]) < w and 0 < min(t["y"]) and max(t["y"]) < h
    res = s["scenario_effective"]["arena"]["cell_size_m"]
    if s["status"] != "fell" and not s["move_timeouts"]:  # the trunk ends at the final cell
        end = (np.array(s["final_cell"][::-1]) + 0.5) * res
        assert np.hypot(t["x"][-1] - end[0], t["y"][-1] - end[1]) < 0.3
    assert np.all(np.abs(t["roll"]) < 1.6) and np.all(np.abs(t["yaw"]) <= np.pi)
    done = export(rec, tmp_path / "out")
    assert done["rows"] == {"decisions": s["decisions"], "trajectory": len(t["x"]),
                            "events": len(kinds)}
    for table in ("decisions", "trajectory", "events"):
        with open(tmp_path / "out" / f"{table}.csv", newline="") as f:
            assert len(list(csv.DictReader(f))) == done["rows"][table]
        assert pq.read_table(tmp_path / "out" / f"{table}.parquet").num_rows == done["rows"][
            table]
    assert json.loads((tmp_path / "out" / "summary.json").read_text()) == s


def test_rough_run_has_every_kind_of_event(runs: dict) -> None:
    rrd, s = runs["rough"]
    assert s["status"] == "fell" and s["collisions"] > 0 and s["move_timeouts"] > 0
    ev, _ = event_table(load(rrd))
    assert ev["kind"][-1] == "fall" and ev["sim_time_s"][-1] == pytest.approx(s["sim_time_s"])
    assert ev["decision"][-1] == s["decisions"]
    assert all(ev["obstacle"][k] for k, kind in enumerate(ev["kind"]) if kind == "collision")
    assert all("timeout" in w for w, kind in zip(ev["what"], ev["kind"], strict=True)
               if kind == "timeout")
