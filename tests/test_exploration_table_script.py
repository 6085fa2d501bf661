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
