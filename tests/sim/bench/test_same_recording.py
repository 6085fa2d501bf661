"""sim/bench/same_recording.py: two recordings of one run are the same; of another, not."""

from __future__ import annotations

from pathlib import Path

from trailblaze.sim.bench.same_recording import differences
from trailblaze.sim.episode.runner import run_scenario


def test_same_run_same_rows_other_seed_differs(tmp_path: Path, quick_scenario) -> None:
    paths = []
    for k, seed in enumerate((3, 3, 4)):
        p = tmp_path / f"{k}.rrd"
        run_scenario(quick_scenario(seed=seed, decisions=3), rrd_path=p, handle_signals=False)
        paths.append(p)
    diff, rows = differences(paths[0], paths[1])
    assert diff == [] and rows > 50
    diff, _ = differences(paths[0], paths[2])
    assert any(line.startswith("decisions:") for line in diff)
