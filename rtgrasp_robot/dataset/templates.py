"""Reasoning templates and the three answer variants of the dataset.

``reasoning_templates.yaml`` (next to this module) holds, per household category, templates
written for this project that describe the shape and give a grasp strategy. A sample's answer is
built by :func:`build_answer`:

- ``rt``: a template drawn at random for the category, a sentence on where the object lies, the pose;
- ``no-reasoning-a``: the pose only;
- ``no-reasoning-b``: the pose, after simple labels saying what x, y and theta are.
"""

from __future__ import annotations

import random
import re
from dataclasses import dataclass
from pathlib import Path

from rtgrasp_robot.answer import Pose, format_answer, format_pose
from rtgrasp_robot.config.loader import load_yaml_file
from rtgrasp_robot.errors import ConfigError

TEMPLATES_PATH = Path(__file__).with_name("reasoning_templates.yaml")
TEMPLATES_FORMAT = "rtgrasp-reasoning-templates/1"
VARIANTS = ("rt", "no-reasoning-a", "no-reasoning-b")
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


def build_answer(variant: str, pose: Pose, category: str, templates: ReasoningTemplates, rng: random.Random) -> str:
    """The target answer of one sample.

    Raises:
        ValueError: Unknown variant.
    """
    if variant == "rt":
        reasoning = f"{templates.draw(category, rng)} {position_sentence(pose.x, pose.y)}"
        return format_answer(reasoning, pose)
    if variant == "no-reasoning-a":
        return format_pose(pose)
    if variant == "no-reasoning-b":
        labels = "x is the grasp centre's horizontal position and y its vertical position, both as fractions of the image size; theta is the gripper's angle in radians."
        return format_answer(labels, pose)
    raise ValueError(f"unknown variant {variant!r}; choose one of: {', '.join(VARIANTS)}")
