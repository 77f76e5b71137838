"""Screenshot a trial log in Rerun's web viewer, rendered by headless Chromium (SwiftShader).

    .venv/bin/python docs/replay_screenshot.py logs/<session>/<trial>.rrd docs/replay-arm.png

It serves the file over HTTP and Rerun's web viewer (``rerun --web-viewer``) on 127.0.0.1,
opens the viewer on the file in headless Chromium (``apt-get install chromium``; WebGL through
SwiftShader, no GPU needed), and saves the page once two screenshots a few seconds apart
differ in almost no pixel (the viewer has loaded the file and drawn it). The processes stop
at the end.
"""

from __future__ import annotations

import argparse
import base64
import functools
import http.server
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.parse
import urllib.request
from pathlib import Path

CHROMIUM_FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--disable-dev-shm-usage",
    "--hide-scrollbars",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
)
START_TIMEOUT_S = 30.0
SETTLE_PERIOD_S = 5.0
SETTLED_PIXEL_FRACTION = 0.001
"""Two screenshots that differ in fewer pixels than this share show a page that is done."""


class _FileHandler(http.server.SimpleHTTPRequestHandler):
    """Serves a folder to the viewer's page, which comes from another port (CORS)."""

    def end_headers(self) -> None:
        self.send_header("Access-Control-Allow-Origin", "*")
        super().end_headers()

    def log_message(self, *args) -> None:
        pass


def free_port() -> int:
    """A TCP port nothing listens on now."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def wait_listening(port: int, timeout_s: float) -> None:
    """Return once 127.0.0.1:``port`` accepts connections; raise ``TimeoutError`` otherwise."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise TimeoutError(f"nothing listens on port {port} after {timeout_s:.0f} s")


def page_socket(debug_port: int) -> str:
    """The DevTools WebSocket URL of Chromium's first page."""
    with urllib.request.urlopen(f"http://127.0.0.1:{debug_port}/json") as answer:
        targets = json.load(answer)
    return next(t["webSocketDebuggerUrl"] for t in targets if t["type"] == "page")


def screenshot(ws_url: str, url: str, out: Path, width_px: int, height_px: int, timeout_s: float) -> None:
    """Open ``url`` and save the page as PNG once it stops changing (at most ``timeout_s``)."""
    from websockets.sync.client import connect

    with connect(ws_url, max_size=None) as ws:
        ids = iter(range(1, 1_000_000))

        def call(method: str, **params) -> dict:
            request_id = next(ids)
            ws.send(json.dumps({"id": request_id, "method": method, "params": params}))
            while True:
                message = json.loads(ws.recv())
                if message.get("id") == request_id:
                    return message.get("result", {})

        call("Emulation.setDeviceMetricsOverride", width=width_px, height=height_px, deviceScaleFactor=1, mobile=False)
        call("Page.navigate", url=url)
        deadline = time.monotonic() + timeout_s
        previous = None
        while True:
            time.sleep(SETTLE_PERIOD_S)
            shot = base64.b64decode(call("Page.captureScreenshot", format="png")["data"])
            if (previous is not None and changed_fraction(previous, shot) < SETTLED_PIXEL_FRACTION) or time.monotonic() > deadline:
                break
            previous = shot
    out.write_bytes(shot)


def changed_fraction(a_png: bytes, b_png: bytes) -> float:
    """Share of pixels that differ between two PNG images of one size."""
    import io

    import numpy as np
    from PIL import Image

    a, b = (np.asarray(Image.open(io.BytesIO(png)).convert("RGB")) for png in (a_png, b_png))
    return float(np.any(a != b, axis=-1).mean())


def stop(process: subprocess.Popen) -> None:
    """Stop a process started in its own session, with its children."""
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        process.wait(timeout=10)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rrd", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--size", default="1400x900", help="page size WIDTHxHEIGHT [px]")
    parser.add_argument("--timeout-s", type=float, default=300.0, help="longest wait for the page to settle [s]")
    args = parser.parse_args(argv)
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        print("chromium is not installed (apt-get install -y chromium)", file=sys.stderr)
        return 2
    rerun_cli = Path(sys.executable).parent / "rerun"
    width_px, height_px = (int(v) for v in args.size.split("x"))
    web_port, debug_port = free_port(), free_port()
    files = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(_FileHandler, directory=str(args.rrd.resolve().parent)))
    threading.Thread(target=files.serve_forever, daemon=True).start()
    rrd_url = f"http://127.0.0.1:{files.server_address[1]}/{urllib.parse.quote(args.rrd.name)}"
    viewer = subprocess.Popen(
        [str(rerun_cli), "--web-viewer", "--bind", "127.0.0.1", "--web-viewer-port", str(web_port), rrd_url],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        env={**os.environ, "BROWSER": "true"},
    )
    with tempfile.TemporaryDirectory() as profile:
        browser = subprocess.Popen(
            [
                chromium,
                *CHROMIUM_FLAGS,
                f"--remote-debugging-port={debug_port}",
                f"--user-data-dir={profile}",
                f"--window-size={width_px},{height_px}",
                "about:blank",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        try:
            wait_listening(web_port, START_TIMEOUT_S)
            wait_listening(debug_port, START_TIMEOUT_S)
            page = f"http://127.0.0.1:{web_port}/?url={urllib.parse.quote(rrd_url, safe='')}"
            screenshot(page_socket(debug_port), page, args.out, width_px, height_px, args.timeout_s)
        finally:
            stop(browser)
            stop(viewer)
            files.shutdown()
    print(f"{args.out}: {args.out.stat().st_size / 1000:.0f} kB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
