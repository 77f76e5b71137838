"""Training samples: the chat prompt with the image, the answer as the only supervised tokens."""

from __future__ import annotations

import random
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import cv2
import numpy as np

from rtgrasp_robot.answer import answer_separator
from rtgrasp_robot.dataset.build import load_fold
from rtgrasp_robot.dataset.splits import FOLDS
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.predictors.rtgrasp.conversation import Conversation, Turn

IGNORE = -100
IMAGE_UNUSED = np.zeros((1, 1, 3), np.uint8)
"""The image a prompt's :class:`Conversation` carries: the template only marks where the image goes."""
ROLES: dict[str, Literal["user", "assistant"]] = {"human": "user", "gpt": "assistant"}
"""LLaVA's conversation roles, as chat-template roles."""


def training_entries(data_dir: Path, variant: str, split: str, fold: int) -> list[dict[str, Any]]:
    """The samples to train on for fold ``fold``: every other fold."""
    out = []
    for k in range(FOLDS):
        if k != fold:
            out.extend(load_fold(data_dir, split, k, variant))
    return out


def source_image(entry: dict[str, Any]) -> str:
    """The Cornell image a sample was cut from (datasets built before it was recorded: its id's prefix)."""
    return entry.get("source_image") or entry["id"].split("_")[0]


def hold_out_images(entries: list[dict[str, Any]], count: int, seed: int) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Split training entries into training and validation by whole source images.

    ``count`` images, drawn with ``seed``, give one sample each to the validation set, and none of
    their samples is trained on: the validation curve then measures images the model has not
    seen, not augmentations of training images.

    Returns:
        The training entries (in their order) and the validation entries.
    """
    rng = random.Random(seed)
    images = sorted({source_image(e) for e in entries})
    held = set(rng.sample(images, min(count, len(images) - 1))) if len(images) > 1 else set()
    by_image: dict[str, list[dict[str, Any]]] = {}
    for entry in entries:
        by_image.setdefault(source_image(entry), []).append(entry)
    validation = [rng.choice(by_image[image]) for image in sorted(held)]
    return [e for e in entries if source_image(e) not in held], validation


def repeat_categories(entries: list[dict[str, Any]], repeats: dict[str, int]) -> list[dict[str, Any]]:
    """The training entries with each sample of a category in ``repeats`` there that many times.

    A pass over the data then shows those categories' samples more often, for a category whose
    grasp lies on a small part (a mug's handle) that one sample in 25 does not teach.

    Args:
        entries: The training entries, each with its ``category``.
        repeats: Times each sample of a category appears (1: once, as without it).

    Raises:
        ConfigError: A category in ``repeats`` that no training sample has.
    """
    present = {e.get("category") for e in entries}
    if missing := sorted(set(repeats) - present):
        known = ", ".join(sorted(c for c in present if c))
        raise ConfigError(missing[0], "--repeat-category", f"no training sample has this category; the data's categories: {known}")
    out = []
    for entry in entries:
        out.extend([entry] * repeats.get(entry.get("category", ""), 1))
    return out


class GraspSamples:
    """A map-style dataset of LLaVA conversation entries (a torch ``Dataset`` by duck typing).

    Args:
        entries: From :func:`training_entries` or :func:`load_fold`.
        data_dir: Where their images are.
    """

    def __init__(self, entries: list[dict[str, Any]], data_dir: Path) -> None:
        self.entries = entries
        self.data_dir = Path(data_dir)

    def __len__(self) -> int:
        return len(self.entries)

    def __getitem__(self, index: int) -> dict[str, Any]:
        entry = self.entries[index]
        path = self.data_dir / entry["image"]
        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if bgr is None:
            raise ConfigError(str(path), "", "missing image; rebuild the dataset")
        turns = [Turn(ROLES[t["from"]], t["value"].replace("<image>\n", "", 1)) for t in entry["conversations"]]
        return {
            "image": cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB),
            "history": turns[:-2],
            "instruction": turns[-2].text,
            "answer": turns[-1].text,
        }


class Collator:
    """Tokenises a batch: ``USER: <image>\\n{instruction} ASSISTANT: {answer}</s>``, with labels
    only on the answer and its end token; the prompt, the image tokens and padding are masked.

    A sample may carry earlier turns (``history``: a refinement dialogue's instruction and wrong
    answer): the prompt is then the whole conversation up to the last ``ASSISTANT:``, built as the
    predictor builds it for a refinement (:meth:`Conversation.messages`), and only the last answer
    is supervised.

    The text is the generation prompt exactly as the predictor builds it, the separator of
    :func:`~rtgrasp_robot.answer.answer_separator`, the answer and the end token. The labels
    start where generation starts: at the first token after the prompt's own tokens, which
    must be a prefix of the whole text's tokens (a tokenizer that merged the prompt's end with
    the answer's start would teach tokens that inference never continues from).

    With ``pose_weight`` other than 1 the batch also carries per-token loss weights
    (:data:`~rtgrasp_robot.training.loss.LOSS_WEIGHTS`): each pose token weighs ``pose_weight``
    times a reasoning token (:mod:`rtgrasp_robot.training.loss`). With ``category_weight``
    other than 1, each token where the reasoning commits to the object's category (the tokens that
    narrow the categories whose templates it can still follow,
    :meth:`~rtgrasp_robot.predictors.rtgrasp.reasoning_trie.TemplateTrie.deciding_positions`)
    weighs ``category_weight``.

    Args:
        processor: The model's processor (chat template, image processor, tokenizer).
        pose_weight: The loss weight of a pose token relative to a reasoning token.
        category_weight: The loss weight of a token that names the category.
        templates: The reasoning templates by category, for ``category_weight``.
    """

    def __init__(
        self, processor: Any, pose_weight: float = 1.0, category_weight: float = 1.0, templates: dict[str, tuple[str, ...]] | None = None
    ) -> None:
        self.processor = processor
        self.tokenizer = processor.tokenizer
        self.pose_weight = pose_weight
        self.category_weight = category_weight
        self.templates = templates
        self._tries: dict[str, Any] = {}

    @property
    def weighted(self) -> bool:
        """Whether the batch carries per-token loss weights."""
        return self.pose_weight != 1.0 or self.category_weight != 1.0

    def _deciding(self, prompt: str, answer_ids: Any) -> list[int]:
        from rtgrasp_robot.answer import answer_separator
        from rtgrasp_robot.answer.templates import load_templates
        from rtgrasp_robot.predictors.rtgrasp.reasoning_trie import TemplateTrie

        key = answer_separator(prompt)
        if key not in self._tries:
            self._tries[key] = TemplateTrie.from_templates(self.tokenizer, prompt, self.templates or load_templates().by_category)
        return self._tries[key].deciding_positions(answer_ids)

    def prompt(self, instruction: str, history: Sequence[Turn] = ()) -> str:
        """The generation prompt, exactly as the predictor builds it.

        Args:
            instruction: The last user turn.
            history: The turns before it, oldest first, starting with a user turn.
        """
        conversation = Conversation(IMAGE_UNUSED, [*history, Turn("user", instruction)])
        return self.processor.apply_chat_template(conversation.messages(), add_generation_prompt=True)

    def text(self, prompt: str, answer: str) -> str:
        """The training text of one sample."""
        return prompt + answer_separator(prompt) + answer + self.tokenizer.eos_token

    def __call__(self, batch: list[dict[str, Any]]) -> dict[str, Any]:
        prompts = [self.prompt(b["instruction"], b.get("history", ())) for b in batch]
        texts = [self.text(p, b["answer"]) for p, b in zip(prompts, batch)]
        images = [b["image"] for b in batch]
        self.tokenizer.padding_side = "right"
        full = self.processor(images=images, text=texts, return_tensors="pt", padding=True)
        labels = full["input_ids"].clone()
        starts = []
        for i, prompt in enumerate(prompts):
            prompt_ids = self.processor(images=images[i], text=prompt, return_tensors="pt")["input_ids"][0]
            if not bool((full["input_ids"][i, : len(prompt_ids)] == prompt_ids).all()):
                raise ValueError(
                    f"the tokenizer merges the prompt's end with the answer's start in {texts[i][-80:]!r}; "
                    "training and generation would see different tokens"
                )
            labels[i, : len(prompt_ids)] = IGNORE
            starts.append(len(prompt_ids))
        labels[full["attention_mask"] == 0] = IGNORE
        batch_out = dict(full) | {"labels": labels}
        if self.weighted:
            from rtgrasp_robot.training.loss import LOSS_WEIGHTS, pose_token_count, token_weights

            counts = [pose_token_count(self.tokenizer, t, b["answer"]) for t, b in zip(texts, batch)]
            weights = token_weights(labels, full["attention_mask"], counts, self.pose_weight)
            if self.category_weight != 1.0:
                for i, (prompt, start) in enumerate(zip(prompts, starts)):
                    for position in self._deciding(prompt, full["input_ids"][i, start:].tolist()):
                        weights[i, start + position] = self.category_weight
            batch_out[LOSS_WEIGHTS] = weights
        return batch_out
