"""Reasoning held to the training templates: a token trie over every template, as the model's
answers spell them.

An ``rt`` model is trained on answers whose reasoning is one template of the object's category,
verbatim (:mod:`rtgrasp_robot.answer.templates`). A small model decoding freely drifts from one
template into another halfway ("This is a spatula-walled cylinder..."), and its pose, trained
after clean reasoning, then follows text it never saw. With ``predictor.reasoning=templates``
each reasoning token must continue some template, so the answer is one whole template: the model
still chooses which, token by token, wherever templates part (first of all, the object's
category), and its pose follows reasoning of the kind it was trained after.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from rtgrasp_robot.answer import POSE_MARKER, answer_separator
from rtgrasp_robot.predictors.rtgrasp.constrained import TokenConstraint


@dataclass
class _Node:
    children: dict[int, _Node] = field(default_factory=dict)
    template: str | None = None
    """Set where a template's last token ends."""
    categories: set[str] = field(default_factory=set)
    """The categories of the templates below."""


class TemplateTrie:
    """Every template's answer tokens, in a trie.

    Args:
        sequences: Each template with its token ids as an answer.
        categories: Each template's category, where known.
    """

    def __init__(self, sequences: dict[str, list[int]], categories: dict[str, str] | None = None) -> None:
        if not sequences:
            raise ValueError("a template trie needs at least one template")
        self.sequences = dict(sequences)
        self.root = _Node()
        self.depth = 0
        for template, ids in sequences.items():
            path = [self.root]
            for token in ids:
                path.append(path[-1].children.setdefault(token, _Node()))
            path[-1].template = template
            if categories and template in categories:
                for node in path:
                    node.categories.add(categories[template])
            self.depth = max(self.depth, len(ids))

    def template_of(self, ids: Iterable[int]) -> str | None:
        """The template whose tokens ``ids`` are (an end token after them is ignored), or
        ``None`` if they are not a whole template's."""
        node = self.root
        for token in ids:
            if token not in node.children:
                return node.template
            node = node.children[token]
        return node.template

    def deciding_positions(self, ids: Iterable[int]) -> list[int]:
        """Where an answer's tokens narrow the categories its reasoning can still be [token
        indices into ``ids``]: the tokens that name, or begin to name, the object.

        The walk stops where the tokens leave every template.

        Args:
            ids: An answer's token ids, from its first.
        """
        positions, node = [], self.root
        for index, token in enumerate(ids):
            child = node.children.get(token)
            if child is None:
                break
            if len(child.categories) < len(node.categories):
                positions.append(index)
            node = child
        return positions

    @classmethod
    def from_templates(cls, tokenizer: Any, prompt: str, by_category: dict[str, tuple[str, ...]]) -> TemplateTrie:
        """:meth:`build` over every category's templates, knowing each one's category."""
        categories = {t: category for category, ts in by_category.items() for t in ts}
        return cls(cls.build(tokenizer, prompt, categories).sequences, categories)

    @classmethod
    def build(cls, tokenizer: Any, prompt: str, templates: Iterable[str]) -> TemplateTrie:
        """The trie of ``templates`` as answers to ``prompt``, tokenised as training tokenises them:
        the prompt, the answer separator, the template, then the pose marker on its own line.

        A template's sequence ends with the first token that reaches its last character, so a
        token that also takes the newline after it is kept, as training saw it.

        Raises:
            ValueError: The tokenizer merges the prompt's end with a template's start.
        """
        prompt_ids = tokenizer(prompt, add_special_tokens=False)["input_ids"]
        start = len(prompt) + len(answer_separator(prompt))
        sequences = {}
        for template in templates:
            text = prompt + answer_separator(prompt) + template + "\n" + POSE_MARKER
            encoded = tokenizer(text, add_special_tokens=False, return_offsets_mapping=True)
            ids, offsets = encoded["input_ids"], encoded["offset_mapping"]
            if ids[: len(prompt_ids)] != prompt_ids:
                raise ValueError(f"the tokenizer merges the prompt's end with the start of template {template[:40]!r}")
            end = start + len(template)
            last = next(k for k in range(len(prompt_ids), len(ids)) if offsets[k][1] >= end)
            sequences[template] = ids[len(prompt_ids) : last + 1]
        return cls(sequences)


class TemplateConstraint(TokenConstraint):
    """The reasoning phase's constraint: a state is a node of a :class:`TemplateTrie`; the
    tokens allowed are its children's, and the end token where a template ends.

    Args:
        trie: The templates.
        eos_token_id: The end token.
        device: Where the allowed-id tensors go (the model's device).
    """

    def __init__(self, trie: TemplateTrie, eos_token_id: int, device: Any = "cpu") -> None:
        self.trie = trie
        self.eos_token_id = eos_token_id
        self.device = device
        self._allowed: dict[int, Any] = {}

    def start(self) -> _Node:
        """The trie's root."""
        return self.trie.root

    def allowed(self, state: _Node) -> Any:
        """The node's children's tokens, and the end token where a template ends (built once per node)."""
        import torch

        key = id(state)
        if key not in self._allowed:
            ids = [*state.children, *([self.eos_token_id] if state.template is not None else [])]
            self._allowed[key] = torch.tensor(ids, dtype=torch.long, device=self.device)
        return self._allowed[key]

    def advance(self, state: _Node, token_id: int) -> _Node:
        """The child the token leads to.

        Raises:
            ValueError: The token continues no template.
        """
        if token_id not in state.children:
            raise ValueError(f"token {token_id} leaves the templates")
        return state.children[token_id]
