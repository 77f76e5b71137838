"""Constrained decoding with outlines-core: only tokens that keep the text on a path to a string
matching the answer format's regular expression (e.g. :data:`~rtgrasp_robot.answer.POSE_REGEX`)
are allowed."""

from __future__ import annotations

import abc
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


class TokenConstraint(abc.ABC):
    """Which tokens may come next, as a state machine over the tokens decoded so far.

    The decode loops take one per phase: the pose phase's is a :class:`RegexConstraint`; a
    reasoning phase may take another (e.g. a trie over the training templates). A state is
    whatever the constraint keeps; the loop only hands it back.
    """

    @abc.abstractmethod
    def start(self) -> Any:
        """The state before the first token."""

    @abc.abstractmethod
    def allowed(self, state: Any) -> Any | None:
        """The token ids allowed next in ``state``, a 1-D long tensor; ``None`` allows any."""

    @abc.abstractmethod
    def advance(self, state: Any, token_id: int) -> Any:
        """The state after ``token_id`` (one that :meth:`allowed` allowed)."""

    def logits_processor(self) -> Any:
        """The constraint as a transformers logits processor, for a decoder that runs ``generate``."""
        return ConstraintLogitsProcessor(self)


class ConstraintLogitsProcessor:
    """A transformers logits processor that masks what a :class:`TokenConstraint` does not allow."""

    def __init__(self, constraint: TokenConstraint) -> None:
        self.constraint = constraint
        self.state = constraint.start()
        self._prompt_len: int | None = None

    def __call__(self, input_ids: Any, scores: Any) -> Any:
        if input_ids.shape[0] != 1:
            raise ValueError("constrained decoding runs one sequence at a time")
        if self._prompt_len is None:
            self._prompt_len = input_ids.shape[1]
        elif input_ids.shape[1] > self._prompt_len:
            self.state = self.constraint.advance(self.state, int(input_ids[0, -1]))
            self._prompt_len = input_ids.shape[1]
        return mask_scores(scores, self.constraint.allowed(self.state))


def mask_scores(scores: Any, allowed: Any | None) -> Any:
    """``scores`` ((1, vocab)) with every token but ``allowed`` at minus infinity; as it is for ``None``."""
    if allowed is None:
        return scores
    import torch

    mask = torch.full_like(scores, float("-inf"))
    mask[:, allowed] = 0.0
    return scores + mask


class RegexConstraint(TokenConstraint):
    """The tokens that keep the text on a path to a match of a regex, from its compiled automaton.

    A state is the automaton's state; the allowed ids of each state are built once, on its first
    visit, so a step is a dictionary look-up and one transition. Once the regex is complete only
    end-of-sequence is allowed, as :class:`RegexLogitsProcessor` does.

    Args:
        index: From :func:`regex_index`.
        eos_token_id: Allowed once the regex is complete.
        device: Where the id tensors live (the logits' device).
    """

    def __init__(self, index: Any, eos_token_id: int, device: Any = "cpu") -> None:
        self.index = index
        self.eos_token_id = eos_token_id
        self.device = device
        self._allowed: dict[int, Any] = {}

    def start(self) -> int:
        """See :meth:`TokenConstraint.start`."""
        return self.index.get_initial_state()

    def allowed(self, state: int) -> Any:
        """See :meth:`TokenConstraint.allowed`."""
        ids = self._allowed.get(state)
        if ids is None:
            import torch

            tokens = [self.eos_token_id] if self.index.is_final_state(state) else sorted(self.index.get_allowed_tokens(state))
            ids = self._allowed[state] = torch.tensor(tokens, dtype=torch.long, device=self.device)
        return ids

    def advance(self, state: int, token_id: int) -> int:
        """See :meth:`TokenConstraint.advance`.

        Raises:
            ValueError: The token is not allowed in ``state``.
        """
        if self.index.is_final_state(state):
            return state
        following = self.index.get_next_state(state, token_id)
        if following is None:
            raise ValueError(f"token {token_id} is not allowed in state {state}")
        return following

    def logits_processor(self) -> RegexLogitsProcessor:
        """outlines-core's own guide, as the predictor used before the lean loop."""
        return RegexLogitsProcessor(self.index, self.eos_token_id)
