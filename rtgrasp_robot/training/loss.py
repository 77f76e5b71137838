"""A training loss that weighs an answer's pose tokens against its reasoning tokens.

An ``rt`` answer is about 60 tokens of reasoning template and 20 of pose (``Grasp: [x=..., y=...,
theta=...]`` and the end token). With every supervised token weighing the same, most of the loss,
and so most of the gradient, goes to the template text, which the model learns to recite long
before it learns where to grasp. ``train --pose-weight W`` makes each pose token weigh ``W`` times
a reasoning token; the loss is the weighted mean over the batch's supervised tokens, so ``W = 1``
is the ordinary mean (and then the Trainer's own loss is used, unchanged).
"""

from __future__ import annotations

from typing import Any

from rtgrasp_robot.answer import POSE_MARKER

LOSS_WEIGHTS = "loss_weights"
"""The batch key of the per-token weights, beside ``labels`` and of the same shape."""


def pose_start(answer: str) -> int:
    """Where an answer's pose begins [characters]: its last ``Grasp:`` marker, or 0 for an answer
    that is all pose (No-Reasoning-A's bare ``[x, y, theta]``)."""
    return max(answer.rfind(POSE_MARKER), 0)


def pose_token_count(tokenizer: Any, text: str, answer: str) -> int:
    """How many of ``text``'s last tokens are the pose and the end token.

    Args:
        tokenizer: The model's tokenizer.
        text: A whole training text, ending in ``answer`` and the end token.
        answer: The supervised answer.
    """
    tail = len(answer) - pose_start(answer) + len(tokenizer.eos_token)
    whole = tokenizer(text, add_special_tokens=False)["input_ids"]
    head = tokenizer(text[: len(text) - tail], add_special_tokens=False)["input_ids"]
    return len(whole) - len(head)


def token_weights(labels: Any, attention_mask: Any, pose_counts: list[int], pose_weight: float) -> Any:
    """Per-token loss weights: ``pose_weight`` on each sample's last ``pose_counts`` real tokens,
    1 on its other supervised tokens, 0 where the labels are masked.

    Args:
        labels: (batch, length) label ids, ``-100`` where not supervised.
        attention_mask: (batch, length), 1 on real tokens; padding is on the right.
        pose_counts: Pose tokens of each sample, from :func:`pose_token_count`.
        pose_weight: The weight of a pose token relative to a reasoning token.
    """
    import torch

    weights = torch.ones(labels.shape, dtype=torch.float32)
    lengths = attention_mask.sum(1).tolist()
    for i, (length, count) in enumerate(zip(lengths, pose_counts)):
        weights[i, max(int(length) - count, 0) : int(length)] = pose_weight
    weights[labels == -100] = 0.0
    return weights


def weighted_token_loss(logits: Any, labels: Any, weights: Any) -> Any:
    """The weighted mean of the next-token cross-entropy over the supervised tokens.

    Args:
        logits: (batch, length, vocabulary) scores; position ``t`` predicts token ``t + 1``.
        labels: (batch, length) label ids, ``-100`` where not supervised.
        weights: (batch, length) weights of the labels, from :func:`token_weights`.
    """
    import torch

    targets = labels[:, 1:].to(logits.device)
    scale = weights[:, 1:].to(logits.device, torch.float32)
    losses = torch.nn.functional.cross_entropy(
        logits[:, :-1].float().reshape(-1, logits.shape[-1]),
        targets.reshape(-1),
        ignore_index=-100,
        reduction="none",
    )
    return (losses * scale.reshape(-1)).sum() / scale.sum().clamp_min(1e-8)


def weighted_trainer_class() -> type:
    """A ``transformers.Trainer`` whose loss is :func:`weighted_token_loss` with the batch's
    :data:`LOSS_WEIGHTS`: a mean per micro-batch, which the Trainer divides by the accumulation
    steps."""
    from transformers import Trainer

    class TokenWeightedTrainer(Trainer):
        loss_is_scaled_for_ga = False

        def compute_loss(self, model: Any, inputs: dict[str, Any], return_outputs: bool = False, num_items_in_batch: Any = None) -> Any:
            inputs = dict(inputs)
            weights, labels = inputs.pop(LOSS_WEIGHTS), inputs.pop("labels")
            outputs = model(**inputs)
            loss = weighted_token_loss(outputs.logits, labels, weights)
            return (loss, outputs) if return_outputs else loss

    return TokenWeightedTrainer
