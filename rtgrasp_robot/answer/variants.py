"""The answer variants: how each one writes a pose, reads it back and constrains its decoding.

======================  ====================================================================
variant                 answer
======================  ====================================================================
``rt``                  a reasoning template of the object's category, a newline, the pose
                        ``Grasp: [x=0.512, y=0.433, theta=-0.785]`` (the paper's RT-Grasp)
``rt-located``          the same, with a sentence on where the grasp lies in the image after
                        the template (this project's addition, not the paper's)
``no-reasoning-a``      the bare pose, ``[0.512, 0.433, -0.785]`` (the paper's No Reasoning-A)
``no-reasoning-b``      a fixed sentence saying what x, y and theta are, a newline, the
                        labelled pose (the paper's No Reasoning-B)
======================  ====================================================================

A trained model keeps its variant in :data:`VARIANT_FILE` (``train`` writes it next to the
weights), so the predictor decodes and parses the answer the model learnt to write.
"""

from __future__ import annotations

import abc
import json
import re
from pathlib import Path
from typing import ClassVar

from rtgrasp_robot.answer.format import (
    BARE_POSE_REGEX,
    POSE_MARKER,
    POSE_REGEX,
    Pose,
    format_answer,
    format_bare_pose,
    format_pose,
    parse_bare_pose,
    parse_pose,
    split_answer,
)
from rtgrasp_robot.errors import ConfigError

POSE_LABELS = (
    "x is the grasp centre's horizontal position and y its vertical position, both as fractions of the image size; "
    "theta is the gripper's angle in radians."
)
"""No Reasoning-B's simple prompt: what x, y and theta are."""

VARIANT_FILE = "answer_variant.json"
VARIANT_FILE_FORMAT = "rtgrasp-answer-variant/1"


class AnswerFormat(abc.ABC):
    """How one variant's answer is written, read and decoded.

    Attributes:
        reasoning: A free-text reasoning phase comes first, decoded without constraints up to
            :attr:`marker`; the pose after it is decoded under :attr:`regex`. Without it,
            :attr:`regex` covers the whole answer.
        marker: Where the reasoning phase ends and the pose starts.
        regex: What constrained decoding enforces (the pose, or the whole answer).
    """

    reasoning: ClassVar[bool] = False
    marker: ClassVar[str] = POSE_MARKER
    regex: ClassVar[str]

    @abc.abstractmethod
    def format(self, pose: Pose, reasoning: str = "") -> str:
        """The answer text for a pose (and, for formats with reasoning, its reasoning).

        Raises:
            ValueError: x or y outside [0, 1], or reasoning given to a format without it.
        """

    @abc.abstractmethod
    def parse(self, text: str) -> Pose:
        """Read the pose of an answer.

        Raises:
            AnswerParseError: No valid pose in the text.
        """

    def split(self, text: str) -> str:
        """The reasoning of an answer: its text before the pose marker."""
        return split_answer(text)[0]


class LabelledPose(AnswerFormat):
    """Reasoning, a newline, ``Grasp: [x=..., y=..., theta=...]``."""

    reasoning = True
    regex = POSE_REGEX

    def format(self, pose: Pose, reasoning: str = "") -> str:
        """See :meth:`AnswerFormat.format`."""
        return format_answer(reasoning, pose)

    def parse(self, text: str) -> Pose:
        """See :meth:`AnswerFormat.parse`."""
        return parse_pose(text)


class BarePose(AnswerFormat):
    """Numbers only: ``[x, y, theta]``."""

    regex = BARE_POSE_REGEX

    def format(self, pose: Pose, reasoning: str = "") -> str:
        """See :meth:`AnswerFormat.format`."""
        if reasoning.strip():
            raise ValueError("the bare pose carries no reasoning")
        return format_bare_pose(pose)

    def parse(self, text: str) -> Pose:
        """See :meth:`AnswerFormat.parse`."""
        return parse_bare_pose(text)


class PromptedPose(AnswerFormat):
    """:data:`POSE_LABELS`, a newline, the labelled pose."""

    regex = re.escape(POSE_LABELS) + r"\n" + POSE_REGEX

    def format(self, pose: Pose, reasoning: str = "") -> str:
        """See :meth:`AnswerFormat.format`."""
        if reasoning.strip():
            raise ValueError("the prompted pose carries no reasoning, only its fixed labels")
        return f"{POSE_LABELS}\n{format_pose(pose)}"

    def parse(self, text: str) -> Pose:
        """See :meth:`AnswerFormat.parse`."""
        return parse_pose(text)


ANSWER_FORMATS: dict[str, AnswerFormat] = {
    "rt": LabelledPose(),
    "rt-located": LabelledPose(),
    "no-reasoning-a": BarePose(),
    "no-reasoning-b": PromptedPose(),
}
"""Every variant's answer format, by variant name."""


def answer_format(variant: str) -> AnswerFormat:
    """The answer format of a variant.

    Raises:
        ValueError: Unknown variant (the message lists the known ones).
    """
    try:
        return ANSWER_FORMATS[variant]
    except KeyError:
        raise ValueError(f"unknown answer variant {variant!r}; choose one of: {', '.join(ANSWER_FORMATS)}") from None


def write_variant_file(folder: Path, variant: str) -> Path:
    """Record in ``folder`` (a model, adapter or run folder) the variant a model was trained on.

    Raises:
        ValueError: Unknown variant.
    """
    answer_format(variant)
    path = Path(folder) / VARIANT_FILE
    path.write_text(json.dumps({"format": VARIANT_FILE_FORMAT, "variant": variant}) + "\n")
    return path


def read_variant_file(folder: Path) -> str | None:
    """The variant recorded in ``folder``, or ``None`` where there is no record.

    Raises:
        ConfigError: The record is malformed or names an unknown variant.
    """
    path = Path(folder) / VARIANT_FILE
    if not path.is_file():
        return None
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ConfigError(str(path), "", f"not valid JSON ({err}); rewrite it or delete it and set predictor.variant") from None
    if not isinstance(doc, dict) or doc.get("format") != VARIANT_FILE_FORMAT:
        raise ConfigError(str(path), "format", f"expected {VARIANT_FILE_FORMAT!r}")
    variant = doc.get("variant")
    if variant not in ANSWER_FORMATS:
        raise ConfigError(str(path), "variant", f"unknown answer variant {variant!r}; choose one of: {', '.join(ANSWER_FORMATS)}")
    return variant
