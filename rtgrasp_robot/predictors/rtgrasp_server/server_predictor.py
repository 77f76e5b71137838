"""RT-Grasp over HTTP: the crop (base64 PNG), the instruction and the history go to an
OpenAI-compatible ``/v1/chat/completions``; the answer's pose is parsed like a local one's.

This lets a robot PC without a GPU use a GPU box. Requests have a timeout and bounded retries
with exponential back-off on timeouts, refused connections and 5xx answers.
"""

from __future__ import annotations

import base64
import json
import socket
import time
import urllib.error
import urllib.request
from typing import Any

import cv2
import numpy as np

from rtgrasp_robot.answer import POSE_REGEX, parse_pose
from rtgrasp_robot.errors import ModelServerError
from rtgrasp_robot.predictors.predictor import GraspPrediction
from rtgrasp_robot.predictors.rtgrasp.conversation import Conversation, ConversationalPredictor
from rtgrasp_robot.predictors.rtgrasp_server.config_server import ServerPredictorConfig

ANSWER_REGEX = rf"[^\n]{{0,1500}}\n{POSE_REGEX}"


def encode_png_data_url(image_rgb: np.ndarray) -> str:
    """An RGB uint8 image as a ``data:image/png;base64,...`` URL."""
    ok, png = cv2.imencode(".png", cv2.cvtColor(image_rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError("could not encode the crop as PNG")
    return "data:image/png;base64," + base64.b64encode(png.tobytes()).decode("ascii")


def openai_messages(conversation: Conversation) -> list[dict[str, Any]]:
    """The conversation in the chat-completions format; the first user turn carries the image."""
    out = []
    for index, turn in enumerate(conversation.turns):
        if index == 0:
            content: Any = [
                {"type": "image_url", "image_url": {"url": encode_png_data_url(conversation.image)}},
                {"type": "text", "text": turn.text},
            ]
        else:
            content = turn.text
        out.append({"role": turn.role, "content": content})
    return out


class ServerPredictor(ConversationalPredictor):
    """A :class:`GraspPredictor` whose model runs on a chat-completions server."""

    name = "rtgrasp-server"

    def __init__(self, config: ServerPredictorConfig) -> None:
        self.config = config
        self.endpoint = config.url.rstrip("/") + "/v1/chat/completions"
        self.last_timing_s: dict[str, float] = {}

    def _post(self, payload: dict[str, Any]) -> dict[str, Any]:
        cfg = self.config
        body = json.dumps(payload).encode("utf-8")
        delay = cfg.backoff_s
        last = "no attempt made"
        for attempt in range(cfg.retries + 1):
            if attempt:
                time.sleep(delay)
                delay *= 2
            request = urllib.request.Request(self.endpoint, data=body, headers={"Content-Type": "application/json"}, method="POST")
            try:
                with urllib.request.urlopen(request, timeout=cfg.timeout_s) as response:
                    raw = response.read()
            except urllib.error.HTTPError as err:
                last = f"HTTP {err.code} {err.reason}"
                if err.code >= 500:
                    continue
                raise ModelServerError(self.config.url, f"{last}: {err.read()[:200]!r}") from None
            except (urllib.error.URLError, TimeoutError, socket.timeout, ConnectionError) as err:
                reason = getattr(err, "reason", err)
                last = f"timed out after {cfg.timeout_s:g} s" if isinstance(reason, (TimeoutError, socket.timeout)) else f"unreachable ({reason})"
                continue
            try:
                return json.loads(raw)
            except (json.JSONDecodeError, UnicodeDecodeError):
                raise ModelServerError(self.config.url, f"the answer is not JSON: {raw[:120]!r}") from None
        raise ModelServerError(self.config.url, f"{last}, after {cfg.retries + 1} attempts")

    def answer(self, conversation: Conversation) -> GraspPrediction:
        """Send the conversation; append and parse the reply.

        Raises:
            ModelServerError: The server is down, slow, failing or answers garbage.
            AnswerParseError: The reply holds no valid pose.
        """
        cfg = self.config
        payload: dict[str, Any] = {
            "model": cfg.model_name,
            "messages": openai_messages(conversation),
            "max_tokens": cfg.max_tokens,
            "temperature": cfg.temperature,
        }
        if cfg.guided_regex:
            payload["guided_regex"] = ANSWER_REGEX
        start = time.perf_counter()
        reply = self._post(payload)
        elapsed = time.perf_counter() - start
        try:
            text = reply["choices"][0]["message"]["content"]
        except (KeyError, IndexError, TypeError):
            raise ModelServerError(self.config.url, f"not a chat completion: {json.dumps(reply)[:160]}") from None
        if not isinstance(text, str):
            raise ModelServerError(self.config.url, "the completion's content is not text")
        self.last_timing_s = {"request": elapsed}
        conversation.add("assistant", text.strip())
        pose = parse_pose(text)
        return GraspPrediction(x=pose.x, y=pose.y, theta_rad=pose.theta_rad, text=text.strip(), timings_s={"request": elapsed})
