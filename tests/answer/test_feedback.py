"""The feedback after a failed grasp: one phrase per kind, shared by ``run --attempts`` and ``dataset build``."""

from __future__ import annotations

import pytest

from rtgrasp_robot.answer.feedback import PHRASES, RETRY_REQUEST, FailureKind, feedback_text


def test_every_kind_has_one_distinct_phrase_that_ends_in_the_request_to_grasp_again() -> None:
    assert set(PHRASES) == set(FailureKind)
    texts = [feedback_text(kind) for kind in FailureKind]
    assert len(set(texts)) == len(texts)
    assert all(text.endswith(" " + RETRY_REQUEST) and "{" not in text for text in texts)
    assert feedback_text(FailureKind.FAILED) == "The grasp failed. Grasp it again."
    assert feedback_text(FailureKind.MISSED) == "The fingers missed the object. Grasp it again."


def test_a_kind_is_taken_by_its_value_and_an_unknown_one_is_refused() -> None:
    assert feedback_text("too_wide") == "The object is too wide for the gripper there. Grasp it again."
    with pytest.raises(ValueError, match="not a failure kind"):
        feedback_text("exploded")
