"""scripts/exploration_table.py: steps to coverage against the oracle and the bound."""

from __future__ import annotations

import json

from scripts.exploration_table import main


def test_table_states_ratios_to_the_oracle_and_resumes(tmp_path) -> None:
    args = ["--worlds", "3:5", "--size", "16", "16", "--obstacles", "4", "--steps", "300",
            "--workers", "1", "--out", str(tmp_path)]
    assert main(["--explorers", "frontier,oracle", *args]) == 0
    assert main(["--explorers", "frontier,tour,oracle", *args]) == 0  # adds tour only
    lines = (tmp_path / "worlds.jsonl").read_text().splitlines()
    assert len(lines) == 4  # two worlds, then the same two with tour added
    t = json.loads((tmp_path / "table.json").read_text())
    s = t["summary"]
    assert s["oracle"]["ratio_to_oracle"] == 1.0
    assert s["frontier"]["ratio_to_oracle"] >= 1.0
    for w in t["worlds"]:
        assert set(w["steps"]) == {"frontier", "tour", "oracle"}
        assert 0 < w["bound"] <= w["steps"]["oracle"][-1] <= w["steps"]["frontier"][-1]
    md = (tmp_path / "table.md").read_text()
    assert "ratio to oracle" in md and "| lower bound |" in md and "| `tour` |" in md


def test_indoor_kind_runs_on_the_floor_plans_of_eval(tmp_path) -> None:
    import numpy as np

    from trailblaze.sim.world.worldsets import indoor_worlds

    assert main(["--explorers", "frontier,oracle", "--kind", "indoor", "--worlds", "3:4",
                 "--size", "20", "30", "--steps", "400", "--workers", "1",
                 "--out", str(tmp_path)]) == 0
    t = json.loads((tmp_path / "table.json").read_text())
    assert t["kind"] == "indoor"
    w = t["worlds"][0]
    assert 0 < w["bound"] <= w["steps"]["oracle"][-1]
    assert "floor plans" in (tmp_path / "table.md").read_text()
    plan = indoor_worlds(20, 30)(3)  # walls, not circles: the floor plan of seed 3
    assert plan.occupied.shape == (20, 30) and np.any(plan.occupied)
    forest = tmp_path / "forest"
    assert main(["--explorers", "oracle", "--worlds", "3:4", "--size", "20", "30",
                 "--obstacles", "4", "--steps", "400", "--workers", "1", "--out", str(forest)]) == 0
    f = json.loads((forest / "table.json").read_text())["worlds"][0]
    assert (f["bound"], f["steps"]["oracle"]) != (w["bound"], w["steps"]["oracle"])
