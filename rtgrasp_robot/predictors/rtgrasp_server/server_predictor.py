"""RT-Grasp over HTTP: the crop (base64 PNG), the instruction and the history go to an
OpenAI-compatible ``/v1/chat/completions``; the answer's pose is parsed like a local one's, by the
answer variant the served model was trained on (``predictor.variant``), and the request asks the
server to hold the answer to that variant's form (``predictor.constraint``; docs/serving.md).

This lets a robot PC without a GPU use a GPU box. Requests go through :class:`ChatClient`
(timeouts, bounded retries with back-off, clear errors).
"""

from __future__ import annotations

import base64
import time
from collections.abc import Callable
from typing import Any

import cv2
import numpy as np

from rtgrasp_robot.answer.variants import AnswerFormat, answer_format
from rtgrasp_robot.errors import ModelServerError
from rtgrasp_robot.net.chat import ChatClient
from rtgrasp_robot.predictors.predictor import GraspPrediction
from rtgrasp_robot.predictors.rtgrasp.conversation import Conversation, ConversationalPredictor
from rtgrasp_robot.predictors.rtgrasp_server.config_server import ServerPredictorConfig

REASONING_REGEX = r"[^\n]{0,1500}\n"
"""What a variant with reasoning may write before its pose: one line of up to 1,500 characters."""

CONSTRAINT_FIELDS: dict[str, Callable[[str], dict[str, Any]]] = {
    "structured-outputs": lambda regex: {"structured_outputs": {"regex": regex}},
    "guided-regex": lambda regex: {"guided_regex": regex},
    "regex": lambda regex: {"regex": regex},
    "none": lambda regex: {},
}
"""The request fields that carry the answer's regex, by ``predictor.constraint``."""


def answer_regex(fmt: AnswerFormat) -> str:
    """The regex a whole served answer of ``fmt`` follows (the reasoning line, where it has one, then its pose)."""
    return (REASONING_REGEX if fmt.reasoning else "") + fmt.regex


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
        self.client = ChatClient(config.url, timeout_s=config.timeout_s, retries=config.retries, backoff_s=config.backoff_s)
        self.format = answer_format(config.variant)
        self.last_timing_s: dict[str, float] = {}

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
        payload.update(CONSTRAINT_FIELDS[cfg.constraint](answer_regex(self.format)))
        start = time.perf_counter()
        try:
            text = self.client.complete(payload)
        except ModelServerError as err:
            if cfg.constraint != "none" and "HTTP 400" in str(err):
                detail = str(err).removeprefix(f"model server {err.url}: ")
                raise ModelServerError(
                    err.url,
                    f"{detail}; if the server does not take predictor.constraint={cfg.constraint}, "
                    "set another (structured-outputs, guided-regex, regex) or none",
                ) from None
            raise
        elapsed = time.perf_counter() - start
        self.last_timing_s = {"request": elapsed}
        conversation.add("assistant", text.strip())
        pose = self.format.parse(text)
        return GraspPrediction(x=pose.x, y=pose.y, theta_rad=pose.theta_rad, text=text.strip(), timings_s={"request": elapsed})
