"""Shared fixtures. The tree mirrors the packages: ``tests/policy/<pkg>/`` and
``tests/sim/<pkg>/`` test ``trailblaze.policy.<pkg>`` and ``trailblaze.sim.<pkg>``; the files
at the top test the whole (architecture, packaging, contracts, pinned behaviour, fuzzing).

Paths to the package's data come from ``trailblaze.resources`` (the one home of those paths),
so a test reads the same files an installed package would.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest

from trailblaze.resources import SCENARIOS_DIR

os.environ.setdefault("MPLBACKEND", "Agg")

QUICK = SCENARIOS_DIR / "quick.yaml"
"""The small shipped scenario most end-to-end tests run."""


@pytest.fixture
def quick_path() -> Path:
    """``scenarios/quick.yaml``."""
    return QUICK


@pytest.fixture
def quick_scenario() -> Callable[..., object]:
    """``quick_scenario(explorer, locomotion, seed, decisions, **more)``: the quick scenario
    with those fields overridden (``more``: further dotted-path overrides)."""
    from trailblaze.sim.scenario.loading import load_scenario, override

    def make(explorer: str = "frontier", locomotion: str = "planar", seed: int = 0,
             decisions: int = 5, **more: object):
        fields = {"explorer.name": explorer, "locomotion": locomotion, "seed": seed,
                  "limits.max_decisions": decisions}
        fields.update({k.replace("__", "."): v for k, v in more.items()})
        return override(load_scenario(QUICK), fields)

    return make


@pytest.fixture
def one_line(capsys: pytest.CaptureFixture[str]) -> Callable[..., str]:
    """``one_line(*needles)``: what the command wrote to stderr is exactly one non-blank line,
    no traceback, holding every needle; returns that line (the house rule for bad input)."""

    def check(*needles: str) -> str:
        err = capsys.readouterr().err
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and "Traceback" not in err, err
        for n in needles:
            assert n in lines[0], lines[0]
        return lines[0]

    return check


@pytest.fixture
def wait_until_moving() -> Callable[..., None]:
    """``wait_until_moving(rrds, proc, timeout)``: returns once every recording has been written
    at three moments at least 0.5 s apart after it appeared, i.e. the run has made moves.

    The recorder flushes its buffered columns only when it logs a decision (at the first, then
    at most once a second), so a file that grew a third time is past decision 0's move: a
    signal then finds ``decisions >= 1`` however loaded the machine is (a fixed sleep after the
    file appeared did not, on CI's two cores)."""
    import time

    def wait(rrds: list[Path], proc, timeout: float = 120.0) -> None:
        deadline = time.monotonic() + timeout
        seen = {p: (None, 0, 0.0) for p in rrds}  # size, growths, when the last one counted
        while any(n < 3 for _, n, _ in seen.values()):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, f"the runs did not get moving: {seen}"
            now = time.monotonic()
            for p, (size, n, at) in seen.items():
                if not p.exists():
                    continue
                s = p.stat().st_size
                if size is None:
                    seen[p] = (s, 0, now)
                elif s != size and now - at >= 0.5:
                    seen[p] = (s, n + 1, now)
            time.sleep(0.1)

    return wait


@pytest.fixture(autouse=True)
def _ctrl_c_reaches_children() -> None:
    """Every test starts with Python's own Ctrl-C handler. A SIGINT left ignored by an earlier
    test in the same worker is inherited by every process a later test starts (an ignored
    disposition survives exec): the Rerun viewer and server then never stop on Ctrl-C."""
    import signal

    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
