"""Median coverage after given decision counts, per scenario, from a sweep's run summaries.

    python -m scripts.coverage_at runs/sweep-lab-sga 7 13 10 28

A run that ended before a decision count (target reached) counts with its final coverage.
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path


def coverage_at(sweep_dir: Path, decisions: list[int]) -> dict[str, dict]:
    out: dict[str, dict] = {}
    for scen in sorted(p for p in (sweep_dir / "runs").iterdir() if p.is_dir()):
        runs = [json.loads(f.read_text()) for f in sorted(scen.glob("*.json"))]
        runs = [r for r in runs if r.get("status") not in ("error", "interrupted")]
        row: dict = {"runs": len(runs)}
        for d in decisions:
            v = [r["coverage_at_decision"][d - 1] if len(r["coverage_at_decision"]) >= d
                 else r["coverage"] for r in runs]
            row[f"coverage_after_{d}"] = round(statistics.median(v), 4) if v else None
        row["collisions_total"] = sum(r["collisions"] for r in runs)
        row["falls"] = sum(r["status"] == "fell" for r in runs)
        row["interventions_total"] = sum(r["interventions"] for r in runs)
        out[scen.name] = row
    return out


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    print(json.dumps(coverage_at(Path(sys.argv[1]), [int(a) for a in sys.argv[2:]]), indent=2))
