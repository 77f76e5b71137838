"""What the app tells the model after a failed grasp: one phrase table for ``run --attempts`` and
for the correction dialogues ``dataset build --correction-fraction`` writes.

A feedback turn is the failure in words (:data:`PHRASES`, keyed by :class:`FailureKind`) and then
the request to grasp again (:data:`RETRY_REQUEST`), e.g. "The fingers missed the object. Grasp it
again." The trial loop derives the kind from the recorded outcome
(:func:`rtgrasp_robot.record.outcome.failure_kind`); the dataset builder from what its data knows
of a negative grasp, else :attr:`FailureKind.FAILED`.
"""

from __future__ import annotations

from enum import StrEnum


class FailureKind(StrEnum):
    """What went wrong with a grasp, as the feedback names it; journals hold the value."""

    MISSED = "missed"
    """The fingers closed on nothing."""
    SLIPPED = "slipped"
    """The fingers held the object but it did not stay up."""
    TOO_WIDE = "too_wide"
    """The object there is wider than the hand opens (it filled the opening or pushed the fingers apart)."""
    LANDED_ON = "landed_on"
    """A finger or the palm came down on the object instead of around it."""
    HIT_TABLE = "hit_table"
    """The hand touched the table."""
    OFF_OBJECT = "off_object"
    """The grasp point is not on the object (no depth there, or off its outline)."""
    WRONG_PART = "wrong_part"
    """On a part the object is not held by."""
    UNREACHABLE = "unreachable"
    """The arm cannot reach the grasp, or no checked motion gets there."""
    REJECTED = "rejected"
    """The operator saw no lift."""
    FAILED = "failed"
    """A failure the data does not name."""


PHRASES: dict[FailureKind, str] = {
    FailureKind.MISSED: "The fingers missed the object.",
    FailureKind.SLIPPED: "The grasp slipped off the {part}.",
    FailureKind.TOO_WIDE: "The object is too wide for the gripper there.",
    FailureKind.LANDED_ON: "The hand came down on the object instead of around it.",
    FailureKind.HIT_TABLE: "The hand hit the table.",
    FailureKind.OFF_OBJECT: "The grasp is off the object.",
    FailureKind.WRONG_PART: "That is the wrong part of the object.",
    FailureKind.UNREACHABLE: "The arm cannot reach that grasp.",
    FailureKind.REJECTED: "The object was not lifted.",
    FailureKind.FAILED: "The grasp failed.",
}
"""The failure in words; ``{part}`` is the part the fingers held, or "object" where it is unknown."""

RETRY_REQUEST = "Grasp it again."
"""What follows the failure in a feedback turn."""

UNKNOWN_PART = "object"
"""What ``{part}`` reads where no part is known."""


def feedback_text(kind: FailureKind, part: str | None = None) -> str:
    """The feedback turn for a failure.

    Args:
        kind: What went wrong.
        part: The object's part the fingers held, by name, where known (only
            :attr:`FailureKind.SLIPPED` names it).

    Returns:
        E.g. ``"The grasp slipped off the body. Grasp it again."``.

    Raises:
        ValueError: ``kind`` is not a :class:`FailureKind`.
    """
    try:
        phrase = PHRASES[FailureKind(kind)]
    except ValueError:
        raise ValueError(f"{kind!r} is not a failure kind; use one of {', '.join(FailureKind)}") from None
    return f"{phrase.format(part=part or UNKNOWN_PART)} {RETRY_REQUEST}"
