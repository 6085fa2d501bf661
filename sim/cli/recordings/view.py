"""``trailblaze view``: a recording in the Rerun viewer, laid out by the project's current
blueprint (also for recordings written before a layout change), natively or in a browser."""

from __future__ import annotations

import argparse
import signal
import socket
import subprocess
import tempfile
import time
import urllib.parse
import urllib.request
from pathlib import Path
from typing import Any

from trailblaze import console
from trailblaze.sim.errors import InputError
from trailblaze.sim.recording.live import HOST, free_port, has_display, rerun_executable

log = console.logger(__name__)
HELP = "open a recording (.rrd) in the Rerun viewer with the current layout (--web: browser)"
DEFAULT_WEB_PORT = 9090
_MAGIC = b"RRF2"
EXAMPLES = """\
examples:
  trailblaze view runs/quick/run.rrd                    the native viewer (needs a display)
  trailblaze view runs/quick/run.rrd --web              a web viewer on http://127.0.0.1:9090
  trailblaze view runs/quick/run.rrd --web --port 8800  web viewer on 8800, its data on 8801
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "view", help=HELP,
        description="Open a recording written by trailblaze run in the Rerun viewer. The "
        "project's current blueprint (the layout of trailblaze.sim.recording.blueprint) is loaded "
        "after the recording, so it replaces the layout the recording was written with. "
        f"--web serves a web viewer on {HOST} only (port P, its gRPC data server on P+1) "
        "until Ctrl-C (exit 130); from another machine, tunnel both ports with ssh -L. "
        "docs/INSPECT.md.",
        epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("rrd", metavar="RUN.rrd", help="recording written by trailblaze run")
    p.add_argument("--web", action="store_true", help=f"serve a web viewer on {HOST} instead "
                   "of opening the native one (no display needed)")
    p.add_argument("--port", type=int, metavar="P", default=None,
                   help=f"web viewer port (default {DEFAULT_WEB_PORT}; gRPC on P+1); native: "
                   "the viewer's gRPC port (default: a free one)")
    return p


def check_recording(path: str) -> Path:
    """The path of an existing Rerun recording (its magic bytes), else one-line InputError."""
    p = Path(path)
    if not p.is_file():
        raise InputError("no such file", file=path)
    with p.open("rb") as f:
        head = f.read(len(_MAGIC))
    if head != _MAGIC:
        raise InputError("not a Rerun recording (.rrd written by trailblaze run)", file=path)
    return p


def write_blueprint(path: Path) -> Path:
    """The current blueprint as an ``.rbl`` file for the application the recorder writes."""
    from trailblaze.sim.recording.blueprint import APPLICATION_ID, blueprint

    blueprint().save(APPLICATION_ID, str(path))
    return path


def viewer_command(rrd: Path, rbl: Path, *, web: bool, port: int) -> list[str]:
    """The ``rerun`` command line: the recording, then the blueprint (loaded last, it becomes
    the active layout); every server bound to ``HOST``. ``port``: web viewer port (gRPC on
    port + 1) with ``web``, else the native viewer's gRPC port."""
    cmd = [str(rerun_executable()), "--bind", HOST]
    if web:
        cmd += ["--serve-web", "--web-viewer-port", str(port), "--port", str(port + 1)]
    else:
        cmd += ["--port", str(port)]
    return [*cmd, str(rrd), str(rbl)]


def web_url(port: int, host: str = HOST) -> str:
    """The address that opens the web viewer on the recording's gRPC server (port + 1)."""
    proxy = urllib.parse.quote(f"rerun+http://{host}:{port + 1}/proxy", safe="")
    return f"http://{host}:{port}/?url={proxy}"


def _free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((HOST, port))
        except OSError:
            return False
    return True


def _last_line(path: Path) -> str:
    lines = [ln.strip() for ln in path.read_text(errors="replace").splitlines() if ln.strip()]
    return lines[-1] if lines else "no message"


def _answers(port: int) -> bool:
    try:
        with urllib.request.urlopen(f"http://{HOST}:{port}/", timeout=1) as r:
            return int(r.status) == 200
    except OSError:
        return False


def run(args: argparse.Namespace) -> int:
    rrd = check_recording(args.rrd)
    port = args.port
    if port is not None and not 1024 <= port <= (65534 if args.web else 65535):
        raise InputError(f"{port} is not a port; allowed: 1024..65534", field="--port")
    if port is None:
        port = DEFAULT_WEB_PORT if args.web else free_port()
    busy = [q for q in ((port, port + 1) if args.web else (port,)) if not _free(q)]
    if busy:
        raise InputError(f"port {busy[0]} on {HOST} is in use; choose another", field="--port")
    with tempfile.TemporaryDirectory(prefix="trailblaze-view-") as tmp:
        rbl = write_blueprint(Path(tmp) / "blueprint.rbl")
        cmd = viewer_command(rrd, rbl, web=args.web, port=port)
        err_log = Path(tmp) / "rerun.log"
        with err_log.open("wb") as err:
            proc = subprocess.Popen(cmd, stdout=err, stderr=subprocess.STDOUT)
            previous = signal.signal(signal.SIGTERM, _terminated)
            try:
                return _web(proc, port, err_log) if args.web else _native(proc, err_log)
            finally:  # Ctrl-C, SIGTERM or an error: the viewer we started goes with us
                signal.signal(signal.SIGTERM, previous)
                _stop(proc)


def _native(proc: subprocess.Popen[bytes], err_log: Path) -> int:
    rc = proc.wait()
    if rc != 0:
        why = ("no display: neither DISPLAY nor WAYLAND_DISPLAY is set" if not has_display()
               else _last_line(err_log))
        log.error(f"trailblaze view: the native Rerun viewer failed ({why}); use --web to "
                  "serve a web viewer instead")
        return 1
    return 0


def _web(proc: subprocess.Popen[bytes], port: int, err_log: Path) -> int:
    deadline = time.monotonic() + 30.0
    while not _answers(port):
        if proc.poll() is not None:
            log.error(f"trailblaze view: the Rerun web viewer did not start "
                      f"({_last_line(err_log)})")
            return 1
        if time.monotonic() > deadline:
            _stop(proc)
            log.error(f"trailblaze view: the web viewer did not answer on {HOST}:{port} "
                      "within 30 s")
            return 1
        time.sleep(0.2)
    print(f"web viewer: {web_url(port)}", flush=True)
    print(f"  bound to {HOST} only; from another machine: ssh -L {port}:{HOST}:{port} "
          f"-L {port + 1}:{HOST}:{port + 1} THIS_HOST, then open the address above there. "
          "Ctrl-C stops it.", flush=True)
    rc = proc.wait()
    if rc != 0:
        log.error(f"trailblaze view: the Rerun web viewer stopped ({_last_line(err_log)})")
        return 1
    return 0


def _terminated(signum: int, frame: Any) -> None:
    raise SystemExit(128 + signum)


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """End the viewer we started (it may already have the Ctrl-C of the terminal)."""
    if proc.poll() is None:
        proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
