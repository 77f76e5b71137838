"""``replay FILE.rrd --web``: Rerun's web viewer on a trial log, for a machine without a display.

The installed ``rerun`` program (rerun-sdk's) loads the file into a gRPC server and serves the
web viewer's page over HTTP, both on ``--bind`` (127.0.0.1 by default: this machine only; reach
it from elsewhere through an SSH tunnel). The URL printed opens the page connected to the file's
recording. Ctrl-C or SIGTERM stop the server.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import quote

from rtgrasp_robot.errors import RtGraspError, UsageError

WEB_PORT = 9090
GRPC_PORT = 9876
START_TIMEOUT_S = 60.0
STOP_TIMEOUT_S = 10.0
CONNECT_TIMEOUT_S = 1.0
POLL_S = 0.1
ANY_ADDRESS = ("0.0.0.0", "::")


def viewer_command() -> list[str]:
    """The ``rerun`` program beside this Python, or on the PATH, or its module."""
    viewer = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    return [viewer] if viewer else [sys.executable, "-m", "rerun"]


def viewer_url(host: str, web_port: int, grpc_port: int) -> str:
    """The page's URL, connected to the recording's gRPC server."""
    return f"http://{host}:{web_port}/?url=" + quote(f"rerun+http://{host}:{grpc_port}/proxy", safe="")


def _check_port(bind: str, port: int, option: str) -> None:
    """Refuse a port in use on ``bind``.

    Raises:
        UsageError: It is, naming the option that sets it.
    """
    family = socket.AF_INET6 if ":" in bind else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # a port only in TIME_WAIT is free to listen on
        try:
            probe.bind((bind, port))
        except OSError as err:
            raise UsageError(f"cannot listen on {bind}:{port} ({err.strerror or err}); pass another {option}") from None


def _listening(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S):
            return True
    except OSError:
        return False


def _last_line(log: Path) -> str:
    lines = [line for line in log.read_text(encoding="utf-8", errors="replace").splitlines() if line.strip()]
    return lines[-1].strip()[:200] if lines else "no output"


def _stop(child: subprocess.Popen) -> None:
    """Stop the viewer's process group: the ``rerun`` script runs the viewer's binary as its child."""
    for signum in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(child.pid, signum)
        except ProcessLookupError:
            break
        try:
            child.wait(timeout=STOP_TIMEOUT_S)
            break
        except subprocess.TimeoutExpired:
            continue


def serve(rrd: Path, bind: str, web_port: int, grpc_port: int) -> int:
    """Serve the web viewer on ``rrd`` until stopped.

    Args:
        rrd: The trial log.
        bind: The address both servers listen on.
        web_port: The page's HTTP port.
        grpc_port: The recording's gRPC port.

    Returns:
        The exit code: 0 when the server ended by itself.

    Raises:
        UsageError: A port is taken or out of range.
        RtGraspError: The viewer did not start, or did not listen within :data:`START_TIMEOUT_S`.
        StopSignal: Ctrl-C or SIGTERM (the server is stopped first).
    """
    from rtgrasp_robot.stops import StopSignals, pause

    if web_port == grpc_port:
        raise UsageError(f"--web-port and --grpc-port are both {web_port}; give them different ports")
    _check_port(bind, web_port, "--web-port")
    _check_port(bind, grpc_port, "--grpc-port")
    host = "127.0.0.1" if bind in ANY_ADDRESS else bind
    command = viewer_command() + ["--serve-web", "--bind", bind, "--port", str(grpc_port), "--web-viewer-port", str(web_port), str(rrd)]
    with StopSignals(), tempfile.TemporaryDirectory(prefix="rtgrasp-web-") as tmp:
        log = Path(tmp) / "rerun.log"
        with open(log, "wb") as out:
            try:
                child = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
            except OSError as err:
                raise RtGraspError(f"could not start the Rerun viewer ({err}); is rerun-sdk installed?") from None
        try:
            deadline = time.monotonic() + START_TIMEOUT_S
            while not (_listening(host, web_port) and _listening(host, grpc_port)):
                if child.poll() is not None:
                    raise RtGraspError(f"the Rerun web viewer exited with code {child.returncode} before it listened: {_last_line(log)}")
                if time.monotonic() > deadline:
                    raise RtGraspError(
                        f"the Rerun web viewer did not listen on {host}:{web_port} within {START_TIMEOUT_S:.0f} s: {_last_line(log)}"
                    )
                pause(POLL_S)
            print(f"web viewer: {viewer_url(host, web_port, grpc_port)}", flush=True)
            print(f"serving {rrd} on {bind} (ports {web_port} and {grpc_port}); Ctrl-C stops it", flush=True)
            while child.poll() is None:
                pause(POLL_S)
            return 0 if child.returncode == 0 else 1
        finally:
            _stop(child)
