"""``trailblaze inspect`` on real recordings: --export, --events, --plot, several recordings
side by side, and bad input (not a recording, another application's, a truncated file)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import rerun as rr
from matplotlib.image import imread

from trailblaze.resources import SCENARIOS_DIR
from trailblaze.sim.cli import main
from trailblaze.sim.episode.runner import run_scenario

QUICK = SCENARIOS_DIR / "quick.yaml"


@pytest.fixture(scope="module")
def rrds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Two short planar quick runs: frontier seed 3, random seed 5 (an arena of its own)."""
    from trailblaze.sim.scenario.loading import load_scenario, override

    tmp = tmp_path_factory.mktemp("inspect")
    out = {}
    for name, explorer, seed in (("front", "frontier", 3), ("rand", "random", 5)):
        s = override(load_scenario(QUICK), {"explorer.name": explorer, "locomotion": "planar",
                                            "seed": seed, "limits.max_decisions": 8})
        out[name] = tmp / f"{name}.rrd"
        run_scenario(s, scenario_path=QUICK, rrd_path=out[name], handle_signals=False)
    return out


def test_export_events_and_plot(rrds: dict[str, Path], tmp_path: Path,
                                capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / "run.png"
    assert main(["inspect", str(rrds["front"]), "--export", str(tmp_path / "x"), "--events",
                 "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    summary = json.loads((tmp_path / "x" / "summary.json").read_text())
    assert f"rows: decisions {summary['decisions']}," in out
    assert "no events" in out  # a planar frontier run on quick: nothing went wrong
    for name in ("decisions", "trajectory", "events"):
        assert (tmp_path / "x" / f"{name}.csv").is_file()
    img = imread(png)
    assert img.shape[0] > 400 and img.shape[1] > 1000 and img.std() > 0.05


def test_compare_two_runs(rrds: dict[str, Path], tmp_path: Path,
                          capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / "cov.png"
    assert main(["inspect", str(rrds["front"]), str(rrds["rand"]), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    lines = {ln.split("  ")[0]: ln for ln in out.splitlines()}
    assert "front" in lines[""] and "rand" in lines[""]
    assert "frontier" in lines["explorer"] and "random" in lines["explorer"]
    assert "*" in lines["coverage (higher better)"]
    assert "note: the seeds differ" in out and "scenarios differ" not in out
    assert imread(png).std() > 0.05
    assert main(["inspect", str(rrds["front"]), str(rrds["rand"]), "--json"]) == 0
    assert [s["explorer"] for s in json.loads(capsys.readouterr().out)] == ["frontier", "random"]


def test_not_a_recording(one_line, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "notes.rrd"
    bad.write_text("not a recording at all\n" * 10)
    assert main(["inspect", str(bad)]) == 2
    one_line("notes.rrd", "not a Rerun recording")
    assert main(["inspect", str(tmp_path / "missing.rrd")]) == 2
    one_line("missing.rrd", "no such file")


def test_another_applications_recording(one_line, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    other = tmp_path / "other.rrd"
    rec = rr.RecordingStream("someone_else")
    rec.save(str(other))
    rec.log("points", rr.Points3D([[0, 0, 0]]))
    rec.flush()
    rec.disconnect()
    assert main(["inspect", str(other), "--export", str(tmp_path / "x")]) == 2
    one_line("other.rrd", "'someone_else'", "not 'trailblaze'")
    assert not (tmp_path / "x").exists()


def _message_starts(data: bytes) -> list[int]:
    """Byte offsets of the messages of an .rrd file (after its 12-byte header, each message
    has a 16-byte header: kind, payload length)."""
    import struct

    off, starts = 12, []
    while off + 16 <= len(data):
        starts.append(off)
        off += 16 + struct.unpack_from("<QQ", data, off)[1]
    return starts


def test_truncated_recording_reads_what_it_holds(one_line, rrds: dict[str, Path], tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """An interrupted write (the file cut inside a message): one line naming what was
    recovered, exit 2; what the whole messages hold is still exported."""
    from trailblaze.sim.recording.reader import read_summary

    data = rrds["front"].read_bytes()
    decisions = read_summary(rrds["front"])["decisions"]
    half = tmp_path / "half.rrd"
    half.write_bytes(data[: len(data) // 2])
    assert main(["inspect", str(half)]) == 2
    line = one_line("half.rrd", "truncated file", "recovered")
    assert "no summary" in line
    # The recorder flushes its chunks late in a short run: cut inside later and later
    # messages until the decisions are among the whole ones but the summary is not.
    for start in reversed(_message_starts(data)[-60:]):
        half.write_bytes(data[: start + 10])
        out = tmp_path / f"x{start}"
        code = main(["inspect", str(half), "--export", str(out)])
        err = capsys.readouterr().err
        assert "Traceback" not in err
        if code == 0:  # only the footer was cut: everything, the summary too, was read
            assert (out / "summary.json").exists()
            continue
        assert code == 2
        rows = (out / "decisions.csv").read_text().splitlines()
        if len(rows) > 1 and not (out / "summary.json").exists():
            assert len(rows) - 1 <= decisions  # header, then the decisions it holds
            return
    raise AssertionError("no cut kept the decisions and lost the summary")
