"""``dataset templates --llm`` drafts and refines templates through a local fixture server."""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest
import yaml

from rtgrasp_robot.cli.main import main


@pytest.fixture
def llm() -> Iterator[tuple[str, list[str]]]:
    """An OpenAI-compatible server on 127.0.0.1: its URL, and every prompt it was sent."""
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
    threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}", seen
    finally:
        server.shutdown()
        server.server_close()


def test_drafts_then_refinements_land_in_a_review_file(tmp_path: Path, llm) -> None:
    url, seen = llm
    rc = main(["dataset", "templates", "--llm", url, "--categories", "mug,bottle", "--out", str(tmp_path / "review.yaml")])
    assert rc == 0
    review = yaml.safe_load((tmp_path / "review.yaml").read_text())
    assert set(review["categories"]) == {"mug", "bottle"}
    assert review["categories"]["mug"][0] == {
        "text": "A mug is a cylinder with a handle; grasp the handle across its width.",
        "accepted": False,
    }
    assert "DRAFTS" in review["note"]
    assert len(seen) == 4 and "draft one" in seen[1], "the refinement request carries the drafts"


@pytest.mark.parametrize(
    ("out", "words"),
    [
        ("reviewed.yaml", "exists; pass --force to replace it"),
        ("folder", "is a folder; give the path of a file"),
        ("no/such/review.yaml", "does not exist; create it first"),
        ("reviewed.yaml/review.yaml", "is a file, not a folder"),
    ],
)
def test_an_output_that_cannot_be_written_fails_before_any_request(tmp_path: Path, capsys, llm, out: str, words: str) -> None:
    url, seen = llm
    (tmp_path / "reviewed.yaml").write_text("categories: {mug: [{text: checked by hand, accepted: true}]}\n")
    (tmp_path / "folder").mkdir()
    rc = main(["dataset", "templates", "--llm", url, "--categories", "mug", "--out", str(tmp_path / out)])
    err = capsys.readouterr().err
    assert rc == 2 and words in err and len(err.strip().splitlines()) == 1, err
    assert seen == [], "the server is not asked when the answer could not be written"
    assert "checked by hand" in (tmp_path / "reviewed.yaml").read_text()


def test_force_replaces_a_review_file(tmp_path: Path, llm) -> None:
    url, seen = llm
    (tmp_path / "review.yaml").write_text("an earlier review\n")
    assert main(["dataset", "templates", "--llm", url, "--categories", "mug", "--out", str(tmp_path / "review.yaml"), "--force"]) == 0
    assert len(seen) == 2 and set(yaml.safe_load((tmp_path / "review.yaml").read_text())["categories"]) == {"mug"}


@pytest.mark.parametrize(
    ("flags", "words"),
    [
        (["--categories", " , "], "--categories names no category"),
        (["--categories", "mug", "--per-category", "0"], "--per-category: must be a whole number, at least 1"),
    ],
)
def test_no_categories_or_templates_to_draft_is_a_usage_error(tmp_path: Path, capsys, llm, flags: list[str], words: str) -> None:
    url, seen = llm
    assert main(["dataset", "templates", "--llm", url, *flags, "--out", str(tmp_path / "review.yaml")]) == 2
    assert words in capsys.readouterr().err and seen == []
