"""Where ``trailblaze run --spawn / --connect`` streams a run live: a checked gRPC URL, or a new
native viewer bound to 127.0.0.1 (not a command itself; ``view`` shares its helpers)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.parse
from pathlib import Path

from trailblaze.sim.errors import InputError

HOST = "127.0.0.1"
"""The only address the viewers we start bind: reach them from elsewhere through ssh -L."""
SCHEMES = ("rerun", "rerun+http", "rerun+https")


def rerun_executable() -> Path:
    """The ``rerun`` viewer binary shipped with rerun-sdk (the version the recorder writes)."""
    import rerun_cli

    return Path(rerun_cli.__file__).parent / "rerun"


def has_display() -> bool:
    """Whether a native window can open (on Linux: DISPLAY or WAYLAND_DISPLAY is set)."""
    return not sys.platform.startswith("linux") or bool(
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def free_port() -> int:
    """A TCP port free on ``HOST`` now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


def answers(host: str, port: int, timeout_s: float = 2.0) -> bool:
    """Whether something accepts a TCP connection at host:port."""
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return True
    except OSError:
        return False


def check_url(url: str) -> str:
    """A Rerun gRPC URL whose server answers, else a one-line InputError on ``--connect``."""
    parts = urllib.parse.urlsplit(url)
    if parts.scheme not in SCHEMES or not parts.hostname:
        raise InputError(f"{url!r} is not a Rerun gRPC URL; allowed: {', '.join(SCHEMES)}"
                         "://HOST:PORT/proxy, e.g. rerun+http://127.0.0.1:9876/proxy",
                         field="--connect")
    try:
        port = parts.port or (80 if parts.scheme == "rerun+http" else 443)
    except ValueError:
        raise InputError(f"{url!r}: the port is not a number", field="--connect") from None
    if not answers(parts.hostname, port):
        raise InputError(f"nothing answers at {parts.hostname}:{port}; start a viewer there "
                         "first (rerun, or rerun --serve-grpc)", field="--connect")
    return url


def spawn_viewer(timeout_s: float = 20.0) -> str:
    """Start a native viewer (its own session: it outlives the run) listening on ``HOST``;
    its gRPC URL once it answers. No display: a one-line InputError on ``--spawn``."""
    if not has_display():
        raise InputError("no display (neither DISPLAY nor WAYLAND_DISPLAY is set); stream to a "
                         "viewer elsewhere with --connect URL, or open the recording afterwards "
                         "with trailblaze view RUN.rrd --web", field="--spawn")
    port = free_port()
    proc = subprocess.Popen(
        [str(rerun_executable()), "--bind", HOST, "--port", str(port), "--expect-data-soon"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + timeout_s
    while not answers(HOST, port, 0.5):
        if proc.poll() is not None or time.monotonic() > deadline:
            raise InputError(f"the Rerun viewer did not start (exit {proc.poll()}); try "
                             "trailblaze view RUN.rrd --web after the run", field="--spawn")
        time.sleep(0.2)
    return f"rerun+http://{HOST}:{port}/proxy"


def live_url(spawn: bool, connect: str | None) -> str | None:
    """The URL to stream to for ``--spawn`` / ``--connect URL`` (None: neither)."""
    if spawn and connect:
        raise InputError("give one of --spawn, --connect", field="--spawn")
    if connect:
        return check_url(connect)
    return spawn_viewer() if spawn else None
