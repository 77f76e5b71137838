"""The model-server backend over real HTTP on 127.0.0.1, against a fixture that runs the tiny model."""

from __future__ import annotations

import base64
import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import cv2
import numpy as np
import pytest

from rtgrasp_robot.answer import Pose
from rtgrasp_robot.answer.variants import ANSWER_FORMATS, answer_format
from rtgrasp_robot.errors import AnswerParseError, ModelServerError
from rtgrasp_robot.llava.tiny import build_tiny_vlm
from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
from rtgrasp_robot.predictors.rtgrasp.conversation import Conversation, Turn
from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor
from rtgrasp_robot.predictors.rtgrasp_server.config_server import ServerPredictorConfig
from rtgrasp_robot.predictors.rtgrasp_server.server_predictor import ServerPredictor, answer_regex
from tests.predictors.test_rtgrasp import observation

SERVED_POSE = Pose(0.25, 0.625, -0.5)
"""The pose a served model of a fixed variant answers (exact in three decimals)."""


class FixtureServer:
    """A chat-completions server on 127.0.0.1 that answers with a tiny model, or misbehaves."""

    def __init__(self, model: RtGraspPredictor) -> None:
        self.model = model
        self.mode = "ok"
        self.requests: list[dict] = []
        fixture = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args) -> None:
                pass

            def do_POST(self) -> None:
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                fixture.requests.append(body)
                if fixture.mode == "slow":
                    time.sleep(1.0)  # a slow server is the behaviour under test
                if fixture.mode == "bad-request":
                    self.send_response(400)
                    self.end_headers()
                    self.wfile.write(b"unknown field")
                    return
                if fixture.mode == "error":
                    self.send_response(500)
                    self.end_headers()
                    self.wfile.write(b"internal error")
                    return
                if fixture.mode == "garbage":
                    payload = b"<html>not json</html>"
                elif fixture.mode == "wrong-shape":
                    payload = json.dumps({"result": "hello"}).encode()
                else:
                    payload = json.dumps({"choices": [{"message": {"role": "assistant", "content": fixture.answer(body)}}]}).encode()
                self.send_response(200)
                self.send_header("Content-Type", "application/json")
                self.end_headers()
                self.wfile.write(payload)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def answer(self, body: dict) -> str:
        if self.mode == "no-pose":
            return "I cannot see the object."
        if self.mode in ANSWER_FORMATS:  # a served model of that variant, answering one fixed pose
            reasoning = "The object is a mug: grasp it by the handle." if answer_format(self.mode).reasoning else ""
            return answer_format(self.mode).format(SERVED_POSE, reasoning)
        messages = body["messages"]
        first = messages[0]["content"]
        data_url = next(part["image_url"]["url"] for part in first if part["type"] == "image_url")
        png = np.frombuffer(base64.b64decode(data_url.split(",", 1)[1]), np.uint8)
        image = cv2.cvtColor(cv2.imdecode(png, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
        text = next(part["text"] for part in first if part["type"] == "text")
        turns = [Turn("user", text)] + [Turn(m["role"], m["content"]) for m in messages[1:]]
        conversation = Conversation(image, turns)
        return self.model.answer(conversation).text

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    model_dir = build_tiny_vlm(tmp_path_factory.mktemp("served") / "model")
    fixture = FixtureServer(RtGraspPredictor(RtGraspPredictorConfig(model=str(model_dir), max_reasoning_tokens=8), model_dir=model_dir))
    yield fixture
    fixture.close()


def client(server: FixtureServer, **settings) -> ServerPredictor:
    return ServerPredictor(ServerPredictorConfig(url=server.url, model_name="tiny", backoff_s=0.01, **settings))


def test_a_prediction_and_a_refinement_over_http(server: FixtureServer) -> None:
    server.mode = "ok"
    predictor = client(server)
    image = np.random.default_rng(1).integers(0, 256, (400, 400, 3), dtype=np.uint8)
    conversation, first = predictor.start(observation(image))
    assert "Grasp: [x=" in first.text and 0 <= first.x <= 1
    second = predictor.refine(conversation, "Grasp the handle instead.")
    assert "Grasp: [x=" in second.text
    sent = server.requests[-1]
    assert sent["model"] == "tiny"
    assert [m["role"] for m in sent["messages"]] == ["user", "assistant", "user"]
    assert sent["messages"][1]["content"] == first.text
    assert sent["messages"][2]["content"] == "Grasp the handle instead."
    assert sent["messages"][0]["content"][0]["image_url"]["url"].startswith("data:image/png;base64,")


@pytest.mark.parametrize(
    ("mode", "settings", "error", "words"),
    [
        ("slow", {"timeout_s": 0.2, "retries": 1}, ModelServerError, "timed out after 0.2 s, after 2 attempts"),
        ("error", {"retries": 2}, ModelServerError, "HTTP 500"),
        ("garbage", {}, ModelServerError, "not JSON"),
        ("wrong-shape", {}, ModelServerError, "not a chat completion"),
        ("no-pose", {}, AnswerParseError, "no 'Grasp"),
    ],
)
def test_server_failures_are_clean_typed_errors(server: FixtureServer, mode: str, settings: dict, error: type, words: str) -> None:
    server.mode = mode
    before = len(server.requests)
    with pytest.raises(error, match=words.replace("(", r"\(").replace(")", r"\)")):
        client(server, **settings).predict(observation(np.zeros((400, 400, 3), np.uint8)))
    if mode == "error":
        assert len(server.requests) - before == 3, "a 5xx is retried"
    server.mode = "ok"


def test_a_server_that_is_down_fails_after_the_retries(tmp_path: Path) -> None:
    predictor = ServerPredictor(ServerPredictorConfig(url="http://127.0.0.1:9", retries=1, backoff_s=0.01, timeout_s=1.0))
    with pytest.raises(ModelServerError, match="unreachable"):
        predictor.predict(observation(np.zeros((400, 400, 3), np.uint8)))


def test_run_with_a_model_server_in_the_sim(server: FixtureServer, tmp_path: Path, screwdriver_objects: Path) -> None:
    from rtgrasp_robot.cli.main import main

    server.mode = "ok"
    rc = main(
        [
            "run",
            "--objects",
            str(screwdriver_objects),
            "--model-server",
            server.url,
            "--model-name",
            "tiny",
            "--limit",
            "1",
            "--out",
            str(tmp_path),
        ]
    )
    assert rc == 0
    session = next(p for p in tmp_path.iterdir() if p.is_dir())
    record = json.loads((session / "journal.jsonl").read_text().splitlines()[0])
    assert record["prediction"] is not None and "Grasp: [x=" in record["prediction"]["text"]


@pytest.mark.parametrize("variant", sorted(ANSWER_FORMATS))
def test_a_served_model_of_each_variant_is_parsed_as_that_variant_and_constrained_to_its_form(server: FixtureServer, variant: str) -> None:
    import re

    server.mode = variant
    prediction = client(server, variant=variant).predict(observation(np.zeros((400, 400, 3), np.uint8)))
    assert (prediction.x, prediction.y, prediction.theta_rad) == pytest.approx((SERVED_POSE.x, SERVED_POSE.y, SERVED_POSE.theta_rad))
    regex = server.requests[-1]["structured_outputs"]["regex"]
    assert regex == answer_regex(answer_format(variant)) and re.fullmatch(regex, prediction.text), (
        "the request holds the answer to the variant's form"
    )
    server.mode = "ok"


def test_a_bare_pose_is_no_answer_for_a_model_said_to_reason(server: FixtureServer) -> None:
    server.mode = "no-reasoning-a"
    with pytest.raises(AnswerParseError):
        client(server).predict(observation(np.zeros((400, 400, 3), np.uint8)))
    server.mode = "ok"


@pytest.mark.parametrize(("constraint", "field"), [("guided-regex", "guided_regex"), ("regex", "regex"), ("none", None)])
def test_the_constraint_goes_in_the_field_the_server_takes(server: FixtureServer, constraint: str, field: str | None) -> None:
    server.mode = "rt"
    client(server, constraint=constraint).predict(observation(np.zeros((400, 400, 3), np.uint8)))
    sent = server.requests[-1]
    fields = {"structured_outputs", "guided_regex", "regex"} & set(sent)
    assert fields == ({field} if field else set())
    if field:
        assert sent[field] == answer_regex(answer_format("rt"))
    server.mode = "ok"


def test_a_server_that_refuses_the_constraint_field_is_told_how_to_change_it(server: FixtureServer) -> None:
    server.mode = "bad-request"
    with pytest.raises(ModelServerError, match=r"HTTP 400.*predictor\.constraint=structured-outputs.*or none") as caught:
        client(server).predict(observation(np.zeros((400, 400, 3), np.uint8)))
    assert str(caught.value).count("model server") == 1
    server.mode = "ok"


def test_run_with_a_served_no_reasoning_a_model(server: FixtureServer, tmp_path: Path, screwdriver_objects: Path) -> None:
    from rtgrasp_robot.cli.main import main

    server.mode = "no-reasoning-a"
    rc = main(
        [
            "run",
            "--objects",
            str(screwdriver_objects),
            "--model-server",
            server.url,
            "--model-name",
            "tiny",
            "--model-variant",
            "no-reasoning-a",
            "--limit",
            "1",
            "--yes",
            "--out",
            str(tmp_path),
        ]
    )
    server.mode = "ok"
    assert rc == 0
    session = next(p for p in tmp_path.iterdir() if p.is_dir())
    record = json.loads((session / "journal.jsonl").read_text().splitlines()[0])
    assert record["prediction"]["text"] == answer_format("no-reasoning-a").format(SERVED_POSE)
