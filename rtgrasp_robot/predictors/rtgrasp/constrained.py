"""Constrained decoding of the pose with outlines-core: only tokens that keep the text on a path
to a string matching :data:`~rtgrasp_robot.answer.POSE_REGEX` are allowed."""

from __future__ import annotations

from typing import Any

from rtgrasp_robot.errors import MissingExtraError


def _outlines_core():
    try:
        import outlines_core
    except ImportError:
        raise MissingExtraError("outlines-core", "core") from None
    return outlines_core


def regex_index(tokenizer: Any, regex: str) -> Any:
    """Compile ``regex`` against a tokenizer's vocabulary (an outlines-core ``Index``)."""
    oc = _outlines_core()
    special = set(tokenizer.all_special_ids)
    by_text: dict[str, list[int]] = {}
    for token_id in range(len(tokenizer)):
        if token_id in special:
            continue
        text = tokenizer.convert_tokens_to_string([tokenizer.convert_ids_to_tokens(token_id)])
        if text:
            by_text.setdefault(text, []).append(token_id)
    vocabulary = oc.Vocabulary(tokenizer.eos_token_id, by_text)
    return oc.Index(regex, vocabulary)


class RegexLogitsProcessor:
    """A transformers logits processor that masks every token the regex cannot continue with.

    Args:
        index: From :func:`regex_index`.
        eos_token_id: Allowed once the regex is complete.
    """

    def __init__(self, index: Any, eos_token_id: int) -> None:
        self.guide = _outlines_core().Guide(index)
        self.eos_token_id = eos_token_id
        self._prompt_len: int | None = None

    def __call__(self, input_ids: Any, scores: Any) -> Any:
        import torch

        if input_ids.shape[0] != 1:
            raise ValueError("constrained decoding runs one sequence at a time")
        if self._prompt_len is None:
            self._prompt_len = input_ids.shape[1]
        elif input_ids.shape[1] > self._prompt_len and not self.guide.is_finished():
            self.guide.advance(int(input_ids[0, -1]))
            self._prompt_len = input_ids.shape[1]
        allowed = [self.eos_token_id] if self.guide.is_finished() else list(self.guide.get_tokens())
        mask = torch.full_like(scores, float("-inf"))
        mask[:, allowed] = 0.0
        return scores + mask
