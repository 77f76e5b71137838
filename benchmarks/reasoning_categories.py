"""Does a reasoning model name the object it sees? The category each answer's reasoning matches, against the object's.

    python benchmarks/reasoning_categories.py SESSION [SESSION ...]

For every trial whose journal line holds a prediction text, the reasoning (the text before the
pose) is matched to the reasoning templates (``rtgrasp_robot/dataset/reasoning_templates.yaml``):
the category of the template that shares the most words with it, a template written out whole
winning outright. A trial counts as named right when that category is the object's. Trials whose
category has no templates are counted apart. Prints the share named right and the confusion.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections import Counter
from pathlib import Path

from rtgrasp_robot.answer.format import split_answer
from rtgrasp_robot.dataset.templates import load_templates
from rtgrasp_robot.trials.journal import SessionDir

_WORD = re.compile(r"[a-z]+")


def words(text: str) -> set[str]:
    """The lowercase words of a text."""
    return set(_WORD.findall(text.lower()))


def matched_category(reasoning: str, by_category: dict[str, tuple[str, ...]]) -> str | None:
    """The category whose template the reasoning is (or shares the most words with); ``None`` for an empty one."""
    if not reasoning.strip():
        return None
    for category, templates in by_category.items():
        if any(template in reasoning for template in templates):
            return category
    said = words(reasoning)
    scored = [(len(said & words(t)) / max(1, len(words(t))), category) for category, templates in by_category.items() for t in templates]
    return max(scored)[1]


def reasoning_of(text: str) -> str:
    """The answer's reasoning: its text before the pose marker."""
    return split_answer(text)[0]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sessions", nargs="+", type=Path, help="session folders written by run")
    args = parser.parse_args(argv)
    by_category = load_templates().by_category
    for path in args.sessions:
        records = [r for r in SessionDir.open(path).journal.read().finished().values() if (r.get("prediction") or {}).get("text")]
        judged = [r for r in records if r.get("category") in by_category]
        said = Counter()
        right = 0
        for r in judged:
            category = matched_category(reasoning_of(r["prediction"]["text"]), by_category)
            said[(r["category"], category)] += 1
            right += category == r["category"]
        share = f"{100 * right / len(judged):.1f}%" if judged else "n/a"
        print(f"{path}: named the right category in {right}/{len(judged)} answers ({share}); "
              f"{len(records) - len(judged)} answers of categories without templates not counted")
        for (truth, category), n in sorted(said.items(), key=lambda item: -item[1])[:15]:
            print(f"  {truth:12s} -> {category}: {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
