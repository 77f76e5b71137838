"""Drafting reasoning templates with an LLM, as the paper did: per-category drafts, then a
refinement that removes redundant or irrelevant sentences, written to a review file in which a
person accepts each template. Works with any OpenAI-compatible chat server."""

from __future__ import annotations

from pathlib import Path

import yaml

from rtgrasp_robot.config.outputs import SOURCE, check_output_file, write_text_atomic
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.net.chat import ChatClient
from rtgrasp_robot.net.urls import url_problem

DRAFT_PROMPT = (
    "Write {n} different short reasoning templates for a robot that must grasp a {category} from above with a "
    "parallel-jaw gripper (opening up to 8 cm). Each template has 2 to 4 sentences: what the object is, its "
    "general shape and structure, and a general grasp strategy (which part to grasp and how to orient the "
    "fingers). Do not mention positions in an image, numbers or angles. One template per line, no numbering."
)
REFINE_PROMPT = (
    "Refine these templates: remove redundant or irrelevant sentences, keep each one correct and self-contained, "
    "keep one template per line with no numbering.\n\n{drafts}"
)


def _lines(text: str) -> list[str]:
    out = []
    for line in text.splitlines():
        line = line.strip().lstrip("-*0123456789.) ").strip()
        if len(line.split()) >= 5:
            out.append(line)
    return out


def draft_templates(
    url: str, model_name: str, categories: list[str], per_category: int, out: Path, *, force: bool = False, client: ChatClient | None = None
) -> Path:
    """Ask the server for drafts and refinements; write ``out`` for review.

    ``out`` is checked before the first request, so a path that cannot be written, or a review
    file that exists (without ``force``), fails at once, not after the server has answered.

    Returns:
        ``out``.

    Raises:
        ConfigError: ``url`` is not an http(s) URL, or ``out`` exists (without ``force``) or
            cannot be written.
        ModelServerError: The server fails.
    """
    problem = url_problem(url)
    if problem is not None:
        raise ConfigError(SOURCE, "--llm", f"{problem} (an OpenAI-compatible server)")
    check_output_file(Path(out), force=force)
    client = client or ChatClient(url)
    review: dict = {
        "format": "rtgrasp-template-review/1",
        "note": "DRAFTS written by an LLM. Read every template; set accepted: true on the correct ones, edit or delete the rest, "
        "then copy the accepted ones into rtgrasp_robot/dataset/reasoning_templates.yaml.",
        "server": url,
        "model": model_name,
        "categories": {},
    }
    for category in categories:
        drafts = client.complete(
            {
                "model": model_name,
                "messages": [{"role": "user", "content": DRAFT_PROMPT.format(n=per_category, category=category)}],
                "temperature": 0.7,
            }
        )
        refined = client.complete(
            {"model": model_name, "messages": [{"role": "user", "content": REFINE_PROMPT.format(drafts=drafts)}], "temperature": 0.0}
        )
        review["categories"][category] = [{"text": t, "accepted": False} for t in _lines(refined)]
    out = Path(out)
    write_text_atomic(out, yaml.safe_dump(review, sort_keys=False, allow_unicode=True, width=120))
    return out
