"""Reasoning templates and the answer variants of the dataset.

``reasoning_templates.yaml`` (next to this module) holds, per household category, templates
written for this project that describe the shape and give a grasp strategy. A sample's answer is
built by :func:`build_answer` from one template drawn for it:

- ``rt``: the template, then the pose (the paper's RT-Grasp);
- ``no-reasoning-a``: the bare pose, numbers only;
- ``no-reasoning-b``: the pose, after simple labels saying what x, y and theta are;
- ``rt-located`` (opt-in, this project's addition): the template, a sentence on where the grasp
  lies in the image (derived from the ground truth, so it gives coarse location supervision
  the other variants lack), then the pose.
"""

from __future__ import annotations

from collections.abc import Callable

from rtgrasp_robot.answer import Pose, answer_format
from rtgrasp_robot.answer.templates import TEMPLATES_FORMAT, TEMPLATES_PATH, ReasoningTemplates, load_templates, reasoning_category

VARIANTS = ("rt", "no-reasoning-a", "no-reasoning-b")
"""The paper's variants, which ``dataset build`` writes by default."""
EXTRA_VARIANTS = ("rt-located",)
"""This project's variants, written when asked for."""
ALL_VARIANTS = VARIANTS + EXTRA_VARIANTS
TEMPLATE_VARIANTS = ("rt", "rt-located")
"""The variants whose answers hold a reasoning template, so they need each image's category."""


def position_sentence(x: float, y: float) -> str:
    """Where the grasp lies in the image, in words, from normalised coordinates."""
    rows = ("upper", "middle", "lower")
    cols = ("left", "centre", "right")
    row, col = rows[min(int(y * 3), 2)], cols[min(int(x * 3), 2)]
    where = "the centre" if (row, col) == ("middle", "centre") else f"the {row} {col}" if row != "middle" else f"the middle {col}"
    return f"The part to grasp lies in {where} of the image."


def _located(template: str, pose: Pose) -> str:
    return f"{template} {position_sentence(pose.x, pose.y)}"


_REASONING: dict[str, Callable[[str, Pose], str]] = {
    "rt": lambda template, pose: template,
    "rt-located": _located,
    "no-reasoning-a": lambda template, pose: "",
    "no-reasoning-b": lambda template, pose: "",
}
"""Each variant's reasoning, from the sample's drawn template and its pose."""


def build_answer(variant: str, pose: Pose, template: str) -> str:
    """The target answer of one sample.

    Args:
        variant: One of :data:`ALL_VARIANTS`.
        pose: The target grasp.
        template: The reasoning template drawn for the sample (every variant of a sample shares
            it, so ``rt`` and ``rt-located`` differ only by the location sentence).

    Raises:
        ValueError: Unknown variant.
    """
    if variant not in _REASONING:
        raise ValueError(f"unknown variant {variant!r}; choose one of: {', '.join(ALL_VARIANTS)}")
    return answer_format(variant).format(pose, _REASONING[variant](template, pose))


__all__ = [
    "ALL_VARIANTS",
    "EXTRA_VARIANTS",
    "TEMPLATES_FORMAT",
    "TEMPLATES_PATH",
    "TEMPLATE_VARIANTS",
    "VARIANTS",
    "ReasoningTemplates",
    "build_answer",
    "load_templates",
    "position_sentence",
    "reasoning_category",
]
