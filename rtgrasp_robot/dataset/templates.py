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

import os

import random
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from rtgrasp_robot.answer import Pose, answer_format
from rtgrasp_robot.config.builtin import package_file
from rtgrasp_robot.config.loader import load_yaml_file
from rtgrasp_robot.errors import ConfigError

TEMPLATES_PATH = package_file("rtgrasp_robot.dataset", "reasoning_templates.yaml")
TEMPLATES_FORMAT = "rtgrasp-reasoning-templates/1"
VARIANTS = ("rt", "no-reasoning-a", "no-reasoning-b")
"""The paper's variants, which ``dataset build`` writes by default."""
EXTRA_VARIANTS = ("rt-located",)
"""This project's variants, written when asked for."""
ALL_VARIANTS = VARIANTS + EXTRA_VARIANTS
TEMPLATE_VARIANTS = ("rt", "rt-located")
"""The variants whose answers hold a reasoning template, so they need each image's category."""
_KEY = re.compile(r"^[a-z0-9_]+$")


@dataclass(frozen=True)
class ReasoningTemplates:
    """Templates by category."""

    by_category: dict[str, tuple[str, ...]]

    def draw(self, category: str, rng: random.Random) -> str:
        """A template for ``category``, at random.

        Raises:
            KeyError: The category has no templates (the message lists the known ones).
        """
        try:
            return rng.choice(self.by_category[category])
        except KeyError:
            raise KeyError(f"no reasoning templates for category '{category}'; known: {', '.join(sorted(self.by_category))}") from None


def load_templates(path: Path = TEMPLATES_PATH) -> ReasoningTemplates:
    """Read and check a templates file.

    Raises:
        ConfigError: Wrong format, a bad category key, or a category without templates.
    """
    doc = load_yaml_file(path)
    if not isinstance(doc, dict) or doc.get("format") != TEMPLATES_FORMAT:
        raise ConfigError(str(path), "format", f"expected {TEMPLATES_FORMAT!r}")
    categories = doc.get("categories")
    if not isinstance(categories, dict) or not categories:
        raise ConfigError(str(path), "categories", "expected a mapping of category to a list of templates")
    out = {}
    for key, templates in categories.items():
        if not isinstance(key, str) or not _KEY.match(key):
            raise ConfigError(str(path), f"categories.{key}", "use lowercase letters, digits and _")
        if not isinstance(templates, list) or not templates or not all(isinstance(t, str) and t.strip() for t in templates):
            raise ConfigError(str(path), f"categories.{key}", "expected a non-empty list of texts")
        out[key] = tuple(t.strip() for t in templates)
    return ReasoningTemplates(out)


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


def reasoning_category(reasoning: str, templates: dict[str, list[str]]) -> str | None:
    """The category whose template the reasoning follows, or ``None`` on a tie or no reasoning."""
    if not reasoning.strip():
        return None
    best = {c: max(len(os.path.commonprefix([reasoning, t])) for t in ts) for c, ts in templates.items()}
    ranked = sorted(best.values(), reverse=True)
    top = max(best, key=best.__getitem__)
    return top if ranked[0] > ranked[1] else None
