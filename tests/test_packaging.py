"""The wheel is a real package: one import name, the model and scenarios inside, and it runs
from any folder without the source tree (installed with ``pip --target`` beside this venv's
dependencies, so the test needs no network and no second torch)."""

from __future__ import annotations

import fcntl
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    # One build at a time: setuptools builds in the source tree's build/, and two xdist
    # workers that both need the wheel would otherwise race there (a flaky error).
    lock = tmp_path_factory.getbasetemp().parent / "trailblaze-wheel.lock"
    with open(lock, "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                        str(out), str(ROOT)], check=True, capture_output=True)
    (whl,) = out.glob("trailblaze-*.whl")
    return whl


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    target = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target",
                    str(target), str(wheel)], check=True, capture_output=True)
    return target


def test_wheel_claims_one_import_name_and_carries_its_data(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names}
    assert tops == {"trailblaze", wheel.name.split("-")[0] + "-" + wheel.name.split("-")[1]
                    + ".dist-info"}
    for data in ("trailblaze/assets/go1/go1.xml", "trailblaze/scenarios/quick.yaml",
                 "trailblaze/scenarios/suites/default.yaml",
                 "trailblaze/scenarios/suites/hardware.yaml",
                 "trailblaze/scenarios/realism/rough_forest.yaml",
                 "trailblaze/scenarios/realism/quick_noisy.yaml",
                 "trailblaze/scenarios/realism/rough.yaml",
                 "trailblaze/scenarios/realism/hardware_like.yaml",
                 "trailblaze/policy/checkpoints/sga.pt", "trailblaze/policy/checkpoints/sga.json",
                 "trailblaze/sim/cli/__init__.py", "trailblaze/policy/mapping/grid.py"):
        assert data in names
    assert not any(n.startswith("tests/") for n in names)


def _run(installed: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(installed), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


def test_installed_wheel_runs_from_an_empty_folder(installed: Path, tmp_path: Path) -> None:
    where = _run(installed, tmp_path, "-c", "import trailblaze; print(trailblaze.__file__)")
    assert where.returncode == 0, where.stderr
    assert where.stdout.strip().startswith(str(installed))
    version = _run(installed, tmp_path, "-m", "trailblaze", "--version")
    assert version.returncode == 0 and version.stdout.strip().endswith(
        __import__("trailblaze").__version__)
    listing = _run(installed, tmp_path, "-m", "trailblaze", "scenarios")
    assert listing.returncode == 0 and "quick" in listing.stdout and "nominal" in listing.stdout
    run = _run(installed, tmp_path, "-m", "trailblaze", "run", "quick", "--max-decisions", "3",
               "--locomotion", "planar", "--json")
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout)
    assert summary["decisions"] == 3 and summary["scenario"] == "quick"
    gym = _run(installed, tmp_path, "-c", "import trailblaze, gymnasium as gym; "
               "env = gym.make('Trailblaze/GridExplore-v0'); env.reset(seed=0); print('ok')")
    assert gym.returncode == 0 and gym.stdout.strip() == "ok", gym.stderr
