"""``trailblaze view`` and ``trailblaze run --connect / --spawn`` with the real rerun binary: the
web viewer bound to 127.0.0.1 answering HTTP, Ctrl-C, the current blueprint, bad files, and a
run streamed live to a local gRPC server while its file is still written whole."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from trailblaze.resources import SCENARIOS_DIR
from trailblaze.sim.cli import main
from trailblaze.sim.cli.recordings.view import viewer_command, write_blueprint
from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.recording.live import answers, free_port, has_display, rerun_executable
from trailblaze.sim.recording.reader import RecordingError, read_recording, read_summary

QUICK = SCENARIOS_DIR / "quick.yaml"
ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def rrd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short planar quick run."""
    from trailblaze.sim.scenario.loading import load_scenario, override

    out = tmp_path_factory.mktemp("view") / "run.rrd"
    s = override(load_scenario(QUICK), {"explorer.name": "frontier", "locomotion": "planar",
                                        "limits.max_decisions": 3})
    run_scenario(s, scenario_path=QUICK, rrd_path=out, handle_signals=False)
    return out


def _listening(port: int) -> list[str]:
    """Local addresses (hex, as /proc/net/tcp writes them) listening on ``port``."""
    out = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not Path(table).exists():
            continue
        for row in Path(table).read_text().splitlines()[1:]:
            local, state = row.split()[1], row.split()[3]
            addr, p = local.split(":")
            if state == "0A" and int(p, 16) == port:  # 0A: LISTEN
                out.append(addr)
    return out


def test_bad_files_are_one_line(one_line, tmp_path: Path) -> None:
    assert main(["view", str(tmp_path / "missing.rrd")]) == 2
    one_line("missing.rrd", "no such file")
    other = tmp_path / "summary.json"
    other.write_text("{}")
    assert main(["view", str(other), "--web"]) == 2
    one_line("summary.json", "not a Rerun recording")


def test_invocation_binds_loopback_and_loads_the_current_blueprint_last(
        rrd: Path, tmp_path: Path) -> None:
    rbl = write_blueprint(tmp_path / "bp.rbl")
    web = viewer_command(rrd, rbl, web=True, port=9100)
    assert web[0] == str(rerun_executable()) and Path(web[0]).is_file()
    assert web[web.index("--bind") + 1] == "127.0.0.1"
    assert web[web.index("--web-viewer-port") + 1] == "9100" and web[web.index("--port") + 1] \
        == "9101"
    assert web[-2:] == [str(rrd), str(rbl)]  # the blueprint after the recording: it wins
    native = viewer_command(rrd, rbl, web=False, port=9200)
    assert "--serve-web" not in native and native[native.index("--bind") + 1] == "127.0.0.1"
    # the .rbl is the project's blueprint, for the recorder's application, made active
    shown = subprocess.run([str(rerun_executable()), "rrd", "print", str(rbl)],
                           capture_output=True, text=True, timeout=60).stdout
    assert 'BlueprintActivationCommand(StoreId(Blueprint, "trailblaze"' in shown
    assert "make_active: true" in shown


def test_web_viewer_serves_on_loopback_until_ctrl_c(rrd: Path) -> None:
    port = free_port()
    while not (1024 <= port <= 65000):
        port = free_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "trailblaze", "view", str(rrd), "--web",
                             "--port", str(port)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT)
    try:
        line = proc.stdout.readline() if proc.stdout else ""
        assert line.startswith(f"web viewer: http://127.0.0.1:{port}/?url="), (
            line, proc.stderr.read() if proc.poll() is not None and proc.stderr else "")
        hint = proc.stdout.readline() if proc.stdout else ""
        assert f"ssh -L {port}:127.0.0.1:{port} -L {port + 1}:127.0.0.1:{port + 1}" in hint
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=30) as r:
            assert r.status == 200 and b"<html" in r.read().lower()
        for p in (port, port + 1):  # web viewer and gRPC server: loopback only
            assert _listening(p) == ["0100007F"], (p, _listening(p))
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=90) == 130
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    time.sleep(0.5)
    assert not answers("127.0.0.1", port, 0.5) and not answers("127.0.0.1", port + 1, 0.5)


@pytest.mark.skipif(has_display(), reason="a display is set: the native viewer would open")
def test_native_viewer_without_display_says_use_web(one_line,
        rrd: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["view", str(rrd)]) == 1
    one_line("no display", "--web")
    assert main(["run", "quick", "--spawn", "--rrd", str(rrd.with_name("x.rrd"))]) == 2
    one_line("--spawn", "no display", "--connect")


def test_connect_streams_live_and_the_file_stays_whole(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    port = free_port()
    received = tmp_path / "received.rrd"
    server = subprocess.Popen([str(rerun_executable()), "--bind", "127.0.0.1", "--port",
                               str(port), "--save", str(received)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 90
        while not answers("127.0.0.1", port, 0.5):
            assert server.poll() is None and time.monotonic() < deadline
            time.sleep(0.2)
        out = tmp_path / "run.rrd"
        url = f"rerun+http://127.0.0.1:{port}/proxy"
        assert main(["run", str(QUICK), "--locomotion", "planar", "--max-decisions", "3",
                     "--rrd", str(out), "--no-progress", "--connect", url]) == 0
        capsys.readouterr()
        # The server writes what it receives as it comes; on a loaded machine the last
        # messages (the summary) can still be on their way when the run returns: wait for
        # them (a bounded wait) before stopping it.
        until = time.monotonic() + 30
        while time.monotonic() < until:
            try:
                if read_recording(received).summary is not None:
                    break
            except (FileNotFoundError, RecordingError):
                pass
            time.sleep(0.5)
    finally:
        server.send_signal(signal.SIGINT)
        server.wait(timeout=90)
    summary = read_summary(out)
    assert summary["decisions"] == 3
    assert main(["inspect", str(out), "--json"]) == 0  # the file: whole, as without --connect
    assert json.loads(capsys.readouterr().out) == summary
    live = read_recording(received)  # what the server got live: the same run, summary too
    assert live.summary == summary


def test_connect_bad_urls_are_one_line(one_line, capsys: pytest.CaptureFixture[str],
                                       tmp_path: Path) -> None:
    out = str(tmp_path / "r.rrd")
    assert main(["run", "quick", "--rrd", out, "--connect", "http://127.0.0.1:1/proxy"]) == 2
    one_line("--connect", "rerun+http")
    assert main(["run", "quick", "--rrd", out, "--connect",
                 f"rerun+http://127.0.0.1:{free_port()}/proxy"]) == 2
    one_line("--connect", "nothing answers")
    assert not Path(out).exists()
