"""What RT-Grasp reads and writes: instructions, and answers that end in a pose.

An answer is a reasoning phase (free text about the object's type, shape and a grasp strategy),
a newline, then the pose written as::

    Grasp: [x=0.512, y=0.433, theta=-0.785]

The ablation's No-Reasoning-A answer is the bare pose, ``[0.512, 0.433, -0.785]``
(:func:`format_bare_pose`, :func:`parse_bare_pose`); :mod:`rtgrasp_robot.answer.variants` says
which variant writes what.

``x`` and ``y`` are the grasp centre normalised by the crop's width and height, in [0, 1];
``theta`` is the closing axis' angle in radians, counter-clockwise on screen from the crop's +x
axis, in (-pi/2, pi/2). Numbers have three decimals (0.4 px on a 400 px crop, 0.06 deg).

:func:`parse_pose` accepts what a model plausibly writes instead: other spacing, round or curly
brackets or none, ``:`` for ``=``, ``θ`` for ``theta``, and any angle, which it folds modulo pi.
"""

from __future__ import annotations

import math
import random
import re
from dataclasses import dataclass

from rtgrasp_robot.errors import AnswerParseError
from rtgrasp_robot.geometry.transforms import wrap_half_pi

POSE_MARKER = "Grasp:"
DECIMALS = 3

INSTRUCTIONS = (
    "Predict a grasp pose for the object in the image.",
    "Where should a parallel gripper grasp this object? Give the grasp pose.",
    "Find a good grasp for the object shown and state its pose.",
    "Look at the image and propose a robotic grasp pose for the object.",
    "Describe the object, then give the grasp pose x, y and theta.",
    "How would a robot pick up this object? Reply with a grasp pose.",
    "Plan a top-down grasp for the object in this picture.",
    "Give the position and angle at which the gripper should close on this object.",
    "Identify the object and output a suitable grasp pose.",
    "Reason about the object's shape, then predict where to grasp it.",
    "Suggest a stable grasp for the item in the image, as x, y and theta.",
    "The robot must pick up the object. Where and at what angle should it grasp?",
)
"""Instruction phrasings; the dataset draws one per sample."""

_NUMBER = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
_PARSE = re.compile(
    r"grasp\s*(?:pose)?\s*[:=]?\s*[\[\(\{]?\s*"
    rf"x\s*[=:]\s*(?P<x>{_NUMBER})\s*[,;]?\s*"
    rf"y\s*[=:]\s*(?P<y>{_NUMBER})\s*[,;]?\s*"
    rf"(?:theta|θ|angle)\s*[=:]\s*(?P<theta>{_NUMBER})\s*(?:rad)?\s*[\]\)\}}]?",
    re.IGNORECASE,
)

_PARSE_BARE = re.compile(rf"[\[\(\{{]\s*(?P<x>{_NUMBER})\s*[,;]\s*(?P<y>{_NUMBER})\s*[,;]\s*(?P<theta>{_NUMBER})\s*(?:rad)?\s*[\]\)\}}]")

_UNIT = r"(?:0\.[0-9]{3}|1\.000)"
_THETA = r"-?(?:0\.[0-9]{3}|1\.(?:[0-4][0-9]{2}|5[0-6][0-9]|570))"
POSE_REGEX = rf"Grasp: \[x={_UNIT}, y={_UNIT}, theta={_THETA}\]"
"""Every well-formed, in-range pose in the canonical form; constrained decoding enforces it."""
BARE_POSE_REGEX = rf"\[{_UNIT}, {_UNIT}, {_THETA}\]"
"""Every well-formed, in-range bare pose (No-Reasoning-A), in its canonical form."""

ANSWER_SEPARATOR = " "
"""What joins a chat prompt that ends in a word (``ASSISTANT:``) to its answer, in training text
and at inference alike (:func:`answer_separator`)."""


@dataclass(frozen=True)
class Pose:
    """A grasp in the crop.

    Attributes:
        x: Normalised column, in [0, 1].
        y: Normalised row, in [0, 1].
        theta_rad: Closing-axis angle, in [-pi/2, pi/2) [rad].
    """

    x: float
    y: float
    theta_rad: float


def _pose_numbers(pose: Pose) -> tuple[str, str, str]:
    """x, y and theta written with three decimals, theta folded into the written range.

    Raises:
        ValueError: x or y outside [0, 1], or a non-finite value.
    """
    for name in ("x", "y"):
        value = getattr(pose, name)
        if not (math.isfinite(value) and 0.0 <= value <= 1.0):
            raise ValueError(f"{name}={value} is not a normalised coordinate in [0, 1]")
    theta = wrap_half_pi(pose.theta_rad)
    # Three decimals cannot write -pi/2 itself; its line is the same as +1.570's within 0.001 rad.
    theta = min(max(theta, -1.570), 1.570)
    return f"{pose.x:.{DECIMALS}f}", f"{pose.y:.{DECIMALS}f}", f"{theta:.{DECIMALS}f}"


def format_pose(pose: Pose) -> str:
    """The canonical pose text, e.g. ``Grasp: [x=0.512, y=0.433, theta=-0.785]``.

    Raises:
        ValueError: x or y outside [0, 1], or a non-finite value.
    """
    x, y, theta = _pose_numbers(pose)
    return f"{POSE_MARKER} [x={x}, y={y}, theta={theta}]"


def format_bare_pose(pose: Pose) -> str:
    """The bare pose text of No-Reasoning-A, e.g. ``[0.512, 0.433, -0.785]``.

    Raises:
        ValueError: x or y outside [0, 1], or a non-finite value.
    """
    return "[" + ", ".join(_pose_numbers(pose)) + "]"


def format_answer(reasoning: str, pose: Pose) -> str:
    """A whole answer: the reasoning phase, a newline, the pose."""
    reasoning = reasoning.strip()
    return f"{reasoning}\n{format_pose(pose)}" if reasoning else format_pose(pose)


def parse_pose(text: str) -> Pose:
    """Read the last pose in an answer.

    Args:
        text: The model's answer.

    Returns:
        The pose, with theta folded into [-pi/2, pi/2).

    Raises:
        AnswerParseError: No pose, a non-finite value, or x or y outside [0, 1].
    """
    matches = list(_PARSE.finditer(text))
    if not matches:
        raise AnswerParseError(text, "no 'Grasp: [x=..., y=..., theta=...]' in the answer")
    return _checked_pose(text, matches[-1])


def parse_bare_pose(text: str) -> Pose:
    """Read the last bare pose, ``[x, y, theta]``, in an answer (No-Reasoning-A's form).

    Round or curly brackets, ``;`` for ``,``, other spacing and any angle (folded modulo pi) are
    accepted, as in :func:`parse_pose`.

    Raises:
        AnswerParseError: No bracketed triple of numbers, a non-finite value, or x or y
            outside [0, 1].
    """
    matches = list(_PARSE_BARE.finditer(text))
    if not matches:
        raise AnswerParseError(text, "no '[x, y, theta]' in the answer")
    return _checked_pose(text, matches[-1])


def _checked_pose(text: str, found: re.Match) -> Pose:
    values = {k: float(found.group(k)) for k in ("x", "y", "theta")}
    for name, value in values.items():
        if not math.isfinite(value):
            raise AnswerParseError(text, f"{name} is not a finite number")
    for name in ("x", "y"):
        if not 0.0 <= values[name] <= 1.0:
            raise AnswerParseError(text, f"{name}={values[name]} lies outside [0, 1]")
    return Pose(values["x"], values["y"], wrap_half_pi(values["theta"]))


def split_answer(text: str) -> tuple[str, str]:
    """Split an answer into its reasoning and the text from the pose marker on."""
    index = text.rfind(POSE_MARKER)
    if index < 0:
        return text.strip(), ""
    return text[:index].strip(), text[index:]


def answer_separator(prompt: str) -> str:
    """What goes between a generation prompt and its answer: :data:`ANSWER_SEPARATOR` after a
    prompt that ends in a word (LLaVA's ``ASSISTANT:``), nothing after one that ends in
    whitespace (chat templates that end the assistant header with a newline)."""
    return "" if not prompt or prompt[-1].isspace() else ANSWER_SEPARATOR


def instruction(rng: random.Random | None = None) -> str:
    """One instruction phrasing, drawn at random (the first one without ``rng``)."""
    return INSTRUCTIONS[0] if rng is None else rng.choice(INSTRUCTIONS)
