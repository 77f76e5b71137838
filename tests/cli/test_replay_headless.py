"""``replay --png`` and ``replay --web``: a trial's log looked at on a machine without a display."""

from __future__ import annotations

import os
import queue
import re
import shutil
import signal
import socket
import subprocess
import threading
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.figures.grasp_picture import OutcomeKind, PictureStyle
from rtgrasp_robot.record.journal import SessionDir
from tests.conftest import HANG_GUARD_S, guard_s, python_cli, subprocess_env
from tests.figures.test_grasp_picture import around, colour_count

CHROMIUMS = ("chromium-headless-shell", "chromium", "chromium-browser")


def center_text(html: str) -> str:
    """What the viewer page's status box holds."""
    found = re.search(r'id="center_text"[^>]*>(.*?)</div>', html, re.DOTALL)
    assert found, "the page has its status box"
    return found.group(1).strip()


def free_ports(count: int) -> list[int]:
    """Ports nothing listens on now, distinct (all held open while they are picked)."""
    probes = [socket.socket() for _ in range(count)]
    try:
        for probe in probes:
            probe.bind(("127.0.0.1", 0))
        return [probe.getsockname()[1] for probe in probes]
    finally:
        for probe in probes:
            probe.close()


def listening(port: int) -> bool:
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=1.0):
            return True
    except OSError:
        return False


def test_png_draws_the_trial_headless_and_keeps_an_existing_file(trial_sessions, tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    scissors, _ = trial_sessions
    record = next(r for r in SessionDir.open(scissors).journal.records() if r.trial == "scissors-2")
    out = tmp_path / "scissors-2.png"
    assert main(["replay", str(scissors / "scissors-2.rrd"), "--png", str(out)]) == 0
    assert f"picture: {out}" in capsys.readouterr().out
    picture = np.asarray(Image.open(out).convert("RGB"))
    f = PictureStyle().frame_px
    assert picture.shape[1] == 400 + 2 * f
    u, v = f + record.prediction.x * 400, f + record.prediction.y * 400
    assert colour_count(around(picture, u, v, 12), OutcomeKind.of(record.status, record.reason).rgb) >= 10
    before = out.read_bytes()
    assert main(["replay", str(scissors / "scissors-3.rrd"), "--png", str(out)]) == 2
    err = capsys.readouterr().err
    assert "exists; pass --force" in err and len(err.strip().splitlines()) == 1 and out.read_bytes() == before
    assert main(["replay", str(scissors / "scissors-3.rrd"), "--png", str(out), "--force"]) == 0
    assert out.read_bytes() != before


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--png", "x.png", "--web"], "--png and --web do not go together"),
        (["--web-port", "9999"], "--web-port and --grpc-port are for --web"),
        (["--web", "--web-port", "0"], "argument --web-port: must be a whole number, at least 1 and at most 65535, got '0'"),
        (["--web", "--web-port", "9999", "--grpc-port", "9999"], "give them different ports"),
    ],
)
def test_bad_options_exit_2_with_one_line(trial_sessions, capsys, extra: list[str], words: str) -> None:
    scissors, _ = trial_sessions
    assert main(["replay", str(scissors / "scissors-1.rrd"), *extra]) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1


def test_a_taken_port_is_named(trial_sessions, capsys) -> None:
    scissors, _ = trial_sessions
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert (
            main(["replay", str(scissors / "scissors-1.rrd"), "--web", "--web-port", str(port), "--grpc-port", str(free_ports(1)[0])]) == 2
        )
    err = capsys.readouterr().err
    assert f"cannot listen on 127.0.0.1:{port}" in err and "pass another --web-port" in err


class WebViewer:
    """A running ``replay --web``."""

    def __init__(self, rrd: Path) -> None:
        self.web_port, self.grpc_port = free_ports(2)
        env = subprocess_env()
        env.pop("DISPLAY", None)
        env.pop("WAYLAND_DISPLAY", None)
        command = python_cli() + ["replay", str(rrd), "--web", "--web-port", str(self.web_port), "--grpc-port", str(self.grpc_port)]
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        self.lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=lambda: [self.lines.put(line) for line in self.process.stdout], daemon=True).start()
        self.url = ""
        while not self.url:
            line = self.lines.get(timeout=HANG_GUARD_S)
            if line.startswith("web viewer: "):
                self.url = line.split(": ", 1)[1].strip()


@pytest.fixture(scope="module")
def web_viewer(trial_sessions) -> Iterator[WebViewer]:
    scissors, _ = trial_sessions
    viewer = WebViewer(scissors / "scissors-2.rrd")
    try:
        yield viewer
    finally:
        if viewer.process.poll() is None:
            viewer.process.send_signal(signal.SIGTERM)
            viewer.process.wait(timeout=HANG_GUARD_S)


def test_web_serves_the_viewer_on_this_machine_and_prints_its_url(web_viewer: WebViewer) -> None:
    import psutil

    assert web_viewer.url.startswith(
        f"http://127.0.0.1:{web_viewer.web_port}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{web_viewer.grpc_port}%2Fproxy"
    )
    with urllib.request.urlopen(web_viewer.url, timeout=guard_s(10.0)) as page:
        assert page.status == 200 and b"Rerun" in page.read()
    wasm = f"http://127.0.0.1:{web_viewer.web_port}/re_viewer_bg.wasm"
    with urllib.request.urlopen(urllib.request.Request(wasm, method="HEAD"), timeout=guard_s(10.0)) as bundle:
        assert bundle.status == 200, "the viewer's own code is served"
    listeners = {(c.laddr.ip, c.laddr.port) for c in psutil.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN}
    ours = {(ip, port) for ip, port in listeners if port in (web_viewer.web_port, web_viewer.grpc_port)}
    assert ours == {("127.0.0.1", web_viewer.web_port), ("127.0.0.1", web_viewer.grpc_port)}, "both servers listen on this machine only"


def test_a_headless_browser_runs_the_viewer_page(web_viewer: WebViewer, tmp_path: Path) -> None:
    browser = next((found for name in CHROMIUMS if (found := shutil.which(name))), None)
    if browser is None:
        pytest.skip("no headless Chromium here (Debian: apt-get install chromium-headless-shell); the HTTP test covers the page")
    with urllib.request.urlopen(web_viewer.url, timeout=guard_s(10.0)) as page:
        served = page.read().decode()
    headless = [] if browser.endswith("headless-shell") else ["--headless"]
    command = [browser, *headless, "--no-sandbox", "--disable-gpu", f"--user-data-dir={tmp_path / 'profile'}", "--dump-dom", web_viewer.url]
    browser_run = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, text=True, start_new_session=True
    )
    try:
        dom, _ = browser_run.communicate(timeout=HANG_GUARD_S)
    finally:
        if browser_run.poll() is None:
            os.killpg(browser_run.pid, signal.SIGKILL)
            browser_run.wait()
    assert 'id="the_canvas_id"' in dom
    # the page's script passed the viewer's browser checks and began loading its bundle from the server:
    # it fills the status box, which the page is served with empty
    assert center_text(served) == ""
    assert "Loading Application Bundle" in center_text(dom)


def test_sigterm_stops_the_viewer_and_frees_its_ports(trial_sessions) -> None:
    scissors, _ = trial_sessions
    viewer = WebViewer(scissors / "scissors-1.rrd")
    assert listening(viewer.web_port) and listening(viewer.grpc_port)
    viewer.process.send_signal(signal.SIGTERM)
    assert viewer.process.wait(timeout=HANG_GUARD_S) == 128 + signal.SIGTERM
    assert not listening(viewer.web_port) and not listening(viewer.grpc_port), "the viewer's own process was stopped too"
