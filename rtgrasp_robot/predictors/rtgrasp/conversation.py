"""A conversation with the model about one image: the paper's interactive refinement."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np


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
        image: The crop, (H, W, 3) uint8 RGB.
        turns: The messages, oldest first.
    """

    image: np.ndarray
    turns: list[Turn] = field(default_factory=list)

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
