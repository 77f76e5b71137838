"""Reasoning templates: per object category, the texts an ``rt`` answer's reasoning is drawn from.

The file ships beside the dataset builder (``rtgrasp_robot/dataset/reasoning_templates.yaml``,
whose header says how templates are written and reviewed). It lives here, below the dataset and
the predictors, because both read it: the builder draws a sample's reasoning from it, and the
``rtgrasp`` predictor can hold a model's reasoning to it
(:mod:`rtgrasp_robot.predictors.rtgrasp.reasoning_trie`).
"""

from __future__ import annotations

import os
import random
import re
from dataclasses import dataclass
from pathlib import Path

from rtgrasp_robot.config.builtin import package_file
from rtgrasp_robot.config.loader import load_yaml_file
from rtgrasp_robot.errors import ConfigError

TEMPLATES_PATH = package_file("rtgrasp_robot.dataset", "reasoning_templates.yaml")
TEMPLATES_FORMAT = "rtgrasp-reasoning-templates/1"
TEMPLATES_FILE = "reasoning_templates.yaml"
"""The name of a templates file, shipped and beside a model trained on it."""
BARE_TEMPLATE_VARIANTS = ("rt",)
"""The answer variants whose reasoning is one template, verbatim."""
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


def reasoning_category(reasoning: str, templates: dict[str, list[str]]) -> str | None:
    """The category whose template the reasoning follows, or ``None`` on a tie or no reasoning."""
    if not reasoning.strip():
        return None
    best = {c: max(len(os.path.commonprefix([reasoning, t])) for t in ts) for c, ts in templates.items()}
    ranked = sorted(best.values(), reverse=True)
    top = max(best, key=best.__getitem__)
    return top if ranked[0] > ranked[1] else None
