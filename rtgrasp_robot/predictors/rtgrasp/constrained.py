"""Constrained decoding with outlines-core: only tokens that keep the text on a path to a string
matching the answer format's regular expression (e.g. :data:`~rtgrasp_robot.answer.POSE_REGEX`)
are allowed."""

from __future__ import annotations

from typing import Any

from rtgrasp_robot.errors import MissingExtraError


def _outlines_core():
    try:
        import outlines_core
    except ImportError:
        raise MissingExtraError("outlines-core", "core") from None
    return outlines_core


def token_texts(tokenizer: Any) -> dict[str, list[int]]:
    """The text each token adds when it follows other text, keyed by that text.

    Every token is decoded after an anchor token and the anchor's own text is cut off, so a
    SentencePiece-style token such as ``▁y`` reads `` y``, as it does inside a sentence; decoded
    alone, a Llama tokenizer drops that space, and a regex that needs it would then be steered to
    tokens the model never saw in training. Special tokens and tokens that add no text are left
    out.
    """
    anchor = tokenizer.encode("a", add_special_tokens=False)[-1:]
    anchor_text = tokenizer.decode(anchor, clean_up_tokenization_spaces=False)
    special = set(tokenizer.all_special_ids)
    ids = [i for i in range(len(tokenizer)) if i not in special]
    decoded = tokenizer.batch_decode([anchor + [i] for i in ids], clean_up_tokenization_spaces=False)
    by_text: dict[str, list[int]] = {}
    for token_id, text in zip(ids, decoded):
        if text.startswith(anchor_text) and len(text) > len(anchor_text):
            by_text.setdefault(text[len(anchor_text) :], []).append(token_id)
    return by_text


def regex_index(tokenizer: Any, regex: str) -> Any:
    """Compile ``regex`` against a tokenizer's vocabulary (an outlines-core ``Index``)."""
    oc = _outlines_core()
    vocabulary = oc.Vocabulary(tokenizer.eos_token_id, token_texts(tokenizer))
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
