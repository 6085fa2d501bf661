"""A run's status is set in one place, ``RunState.end``: it takes only the contract's
statuses, and an interrupt does not replace a fall or an error."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from trailblaze.sim.episode.summary import RunState

ROOT = Path(__file__).resolve().parents[3]


def test_end_sets_the_status_and_keeps_a_fall_over_an_interrupt(quick_scenario) -> None:
    st = RunState(quick_scenario(), None, (0, 0))
    st.end("fell", "trunk on the ground")
    st.end("interrupted", "SIGINT received")
    assert (st.status, st.reason) == ("fell", "trunk on the ground")
    st = RunState(quick_scenario(), None, (0, 0))
    st.end("interrupted", "SIGINT received")
    assert (st.status, st.reason) == ("interrupted", "SIGINT received")
    with pytest.raises(ValueError, match="'done' is not one of target_reached"):
        st.end("done", "")


def test_no_other_code_assigns_a_status() -> None:
    found = []
    for folder in ("sim", "policy", "trailblaze", "scripts"):
        for f in sorted((ROOT / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
                targets = (node.targets if isinstance(node, ast.Assign)
                           else [node.target] if isinstance(node, ast.AugAssign | ast.AnnAssign)
                           else [])
                flat = [e for t in targets for e in (t.elts if isinstance(t, ast.Tuple) else [t])]
                if any(isinstance(e, ast.Attribute) and e.attr == "status" for e in flat):
                    found.append(f"{f.relative_to(ROOT)}:{node.lineno}")
    assert len(found) == 1 and found[0].startswith("sim/episode/summary.py:"), found
