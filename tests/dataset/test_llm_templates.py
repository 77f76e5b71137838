"""``dataset templates --llm`` drafts and refines templates through a local fixture server."""

from __future__ import annotations

import json
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import yaml

from rtgrasp_robot.cli.main import main


def test_drafts_then_refinements_land_in_a_review_file(tmp_path: Path, capsys) -> None:
    seen: list[str] = []

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args) -> None:
            pass

        def do_POST(self) -> None:
            body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
            prompt = body["messages"][-1]["content"]
            seen.append(prompt)
            if prompt.startswith("Refine"):
                content = "1. A mug is a cylinder with a handle; grasp the handle across its width.\n2. Grasp the mug's rim with one finger inside and one outside."
            else:
                content = "draft one about the mug and its handle ok\ndraft two about the mug rim and its wall"
            payload = json.dumps({"choices": [{"message": {"role": "assistant", "content": content}}]}).encode()
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.end_headers()
            self.wfile.write(payload)

    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}"
        rc = main(["dataset", "templates", "--llm", url, "--categories", "mug,bottle", "--out", str(tmp_path / "review.yaml")])
    finally:
        server.shutdown()
    assert rc == 0
    review = yaml.safe_load((tmp_path / "review.yaml").read_text())
    assert set(review["categories"]) == {"mug", "bottle"}
    assert review["categories"]["mug"][0] == {"text": "A mug is a cylinder with a handle; grasp the handle across its width.", "accepted": False}
    assert "DRAFTS" in review["note"]
    assert len(seen) == 4 and "draft one" in seen[1], "the refinement request carries the drafts"
