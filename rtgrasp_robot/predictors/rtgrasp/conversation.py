"""A conversation with the model about one image: the paper's interactive refinement."""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np

from rtgrasp_robot.predictors.predictor import GraspPredictor

if TYPE_CHECKING:
    from rtgrasp_robot.geometry.windows import ObjectWindow
    from rtgrasp_robot.predictors.predictor import GraspPrediction, Observation


@dataclass(frozen=True)
class Turn:
    """One message.

    Attributes:
        role: ``"user"`` (an instruction or a refinement) or ``"assistant"`` (an answer).
        text: Its text.
    """

    role: Literal["user", "assistant"]
    text: str


@dataclass
class Conversation:
    """The image and the turns so far; the first user turn carries the image.

    Attributes:
        image: What the model sees, (H, W, 3) uint8 RGB: the crop, or the object's window of it.
        turns: The messages, oldest first.
        window: The window of the crop that ``image`` shows, where it shows one; the answers'
            x and y are then the window's, and the predictions map them to the crop's.
        crop_size_px: The crop's ``(width, height)`` where ``window`` is set [px].
    """

    image: np.ndarray
    turns: list[Turn] = field(default_factory=list)
    window: ObjectWindow | None = None
    crop_size_px: tuple[int, int] = (0, 0)

    def add(self, role: Literal["user", "assistant"], text: str) -> None:
        """Append a turn.

        Raises:
            ValueError: Two turns of the same role in a row.
        """
        if self.turns and self.turns[-1].role == role:
            raise ValueError(f"two {role} turns in a row")
        self.turns.append(Turn(role, text))

    def messages(self) -> list[dict]:
        """The turns as chat-template messages."""
        out = []
        for index, turn in enumerate(self.turns):
            content: list[dict] = [{"type": "text", "text": turn.text}]
            if index == 0:
                content.insert(0, {"type": "image"})
            out.append({"role": turn.role, "content": content})
        return out


class ConversationalPredictor(GraspPredictor):
    """A predictor that answers conversations, so a grasp can be refined in words."""

    @abc.abstractmethod
    def answer(self, conversation: Conversation) -> GraspPrediction:
        """Generate the next answer of a conversation, append it, and return its pose."""

    def check(self, observation: Observation) -> None:
        """Refuse an observation the model cannot take (raise a ``PredictionError``)."""

    def start(self, observation: Observation) -> tuple[Conversation, GraspPrediction]:
        """Begin a conversation about an observation and answer it."""
        self.check(observation)
        conversation = self.conversation(observation)
        return conversation, self.answer(conversation)

    def conversation(self, observation: Observation) -> Conversation:
        """The conversation an observation begins: its crop and its instruction."""
        return Conversation(observation.crop.color_rgb, [Turn("user", observation.instruction)])

    def predict(self, observation: Observation) -> GraspPrediction:
        """Answer one observation (a conversation of one turn)."""
        return self.start(observation)[1]

    def refine(self, conversation: Conversation, text: str) -> GraspPrediction:
        """Ask again with the history, e.g. "grasp the handle instead" or "rotate 90 degrees".

        Raises:
            ValueError: Empty text.
        """
        if not text.strip():
            raise ValueError("a refinement needs some text")
        conversation.add("user", text.strip())
        return self.answer(conversation)
