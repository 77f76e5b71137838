"""Trial outcomes, their reasons, and the grasps they carry (typed as the journal holds them)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Annotated

from msgspec import Meta, Struct

from rtgrasp_robot.answer.feedback import FailureKind, feedback_text
from rtgrasp_robot.errors import PredictionError
from rtgrasp_robot.sim.hand_rules import HandContact, HandRule, impossible_grasp


class Status(StrEnum):
    """How a trial ended; journals hold the value."""

    SUCCESS = "success"
    FAILURE = "failure"
    ABORTED = "aborted"


class Reason(StrEnum):
    """Why a trial ended as it did; journals hold the value."""

    LIFTED = "lifted"
    CAPTURE_FAILED = "capture_failed"
    NO_GRASP = "no_grasp"
    UNPARSEABLE = "unparseable"
    SERVER_ERROR = "server_error"
    NO_DEPTH = "no_depth"
    UNREACHABLE = "unreachable"
    PLAN_REJECTED = "plan_rejected"
    DRIVER_ERROR = "driver_error"
    MISSED = "missed"
    SLIPPED = "slipped"
    COLLISION = "collision"
    IMPOSSIBLE_GRASP = "impossible_grasp"
    OPERATOR_REJECTED = "operator_rejected"
    SKIPPED = "skipped"
    INTERRUPTED = "interrupted"
    CONNECTION_LOST = "connection_lost"
    NOT_HOME = "not_home"
    BACKEND_ERROR = "backend_error"

    @classmethod
    def of_prediction_error(cls, err: PredictionError) -> Reason:
        """The failure reason a predictor's error names with its ``code``."""
        return cls(err.code)


THETA_BOUND_RAD = 4 * math.pi
"""The largest closing angle a predictor's answer gives, either way [rad]."""

CropFraction = Annotated[float, Meta(ge=0.0, le=1.0)]
"""A position in the crop as a fraction of its width or height; the bounds also refuse NaN."""
Angle = Annotated[float, Meta(ge=-THETA_BOUND_RAD, le=THETA_BOUND_RAD)]
"""A closing angle in the image [rad]; the bounds also refuse NaN."""


class PredictedGrasp(Struct, frozen=True):
    """The grasp a predictor answered, in the crop.

    Attributes:
        x: Centre's column as a fraction of the crop's width.
        y: Centre's row as a fraction of the crop's height.
        theta_rad: Closing direction in the image [rad].
        text: The answer as the predictor wrote it.
    """

    x: CropFraction
    y: CropFraction
    theta_rad: Angle
    text: str = ""


class GraspPose(Struct, frozen=True):
    """The planned grasp in the robot's base frame.

    Attributes:
        x_m: Position [m].
        y_m: Position [m].
        z_m: Position [m].
        yaw_rad: Rotation of the hand about the base's z axis [rad].
        centring_shift_m: How far the deprojection slid the grasp along its closing axis, onto
            the middle of what the fingers close on [m] (0: it did not slide; ``None`` in lines
            written before the slide was recorded).
    """

    x_m: float
    y_m: float
    z_m: float
    yaw_rad: float
    centring_shift_m: float | None = None


@dataclass
class TrialOutcome:
    """How a trial ended.

    Attributes:
        status: Success, failure or aborted.
        reason: Why.
        detail: Human-readable explanation.
        gripper_width_m: Finger width after the lift, when the trial got that far [m].
        prediction: The predicted grasp, when there was one.
        grasp_base: The planned grasp in the base frame, when one was planned.
        durations_s: Time spent per stage [s].
        held_parts: The object's parts a pad touched at the end of the hold, by name, where the
            world has contacts to tell (``None`` on hardware, or when the trial ended sooner).
        hand: The fingers' widest opening and deepest sink up to the end of the hold, in a
            simulated world.
        hand_rule: The rule of a real hand the grasp broke, for an ``impossible_grasp``.
    """

    status: Status
    reason: Reason
    detail: str = ""
    gripper_width_m: float | None = None
    prediction: PredictedGrasp | None = None
    grasp_base: GraspPose | None = None
    durations_s: dict[str, float] = field(default_factory=dict)
    held_parts: tuple[str, ...] | None = None
    hand: HandContact | None = None
    hand_rule: HandRule | None = None


_KIND_OF_REASON: dict[Reason, FailureKind] = {
    Reason.MISSED: FailureKind.MISSED,
    Reason.SLIPPED: FailureKind.SLIPPED,
    Reason.COLLISION: FailureKind.HIT_TABLE,
    Reason.IMPOSSIBLE_GRASP: FailureKind.TOO_WIDE,
    Reason.NO_DEPTH: FailureKind.OFF_OBJECT,
    Reason.UNREACHABLE: FailureKind.UNREACHABLE,
    Reason.PLAN_REJECTED: FailureKind.UNREACHABLE,
    Reason.OPERATOR_REJECTED: FailureKind.REJECTED,
}
"""The failures of a predicted grasp that the model can be told about; the others (a crash, a
driver error, a skip, a stop) end the trial."""

_KIND_OF_RULE: dict[HandRule, FailureKind] = {
    HandRule.STROKE: FailureKind.TOO_WIDE,
    HandRule.CLOSING: FailureKind.TOO_WIDE,
    HandRule.SINK: FailureKind.LANDED_ON,
}


def failure_kind(outcome: TrialOutcome) -> FailureKind | None:
    """What went wrong with the grasp of a failed outcome, as the feedback names it.

    Returns:
        The kind, or ``None`` where the outcome is no failure of the predicted grasp (a success,
        an aborted trial, a crash, a driver error, a prediction that gave no grasp, a skip).
    """
    if outcome.status != Status.FAILURE:
        return None
    if outcome.reason == Reason.IMPOSSIBLE_GRASP and outcome.hand_rule is not None:
        return _KIND_OF_RULE[outcome.hand_rule]
    return _KIND_OF_REASON.get(outcome.reason)


def feedback_for(outcome: TrialOutcome) -> str | None:
    """The feedback turn that tells the model how its grasp failed (:mod:`rtgrasp_robot.answer.feedback`),
    or ``None`` where :func:`failure_kind` is ``None``."""
    kind = failure_kind(outcome)
    if kind is None:
        return None
    parts = [p for p in outcome.held_parts or () if p]
    return feedback_text(kind, parts[0] if parts else None)


def judge_simulated(
    *,
    lift_at_end_m: float,
    lift_after_hold_m: float,
    width_after_close_m: float,
    collision: str | None,
    min_lift_m: float,
    min_width_m: float,
    hand: HandContact | None = None,
) -> tuple[Status, Reason, str]:
    """Decide a simulated trial from physical evidence.

    A trial whose hand touched the table is a ``collision``; one whose fingers did what a real
    Franka Hand cannot (opened past the stroke, sank into the object, closed on an object that
    filled the opening: :func:`~rtgrasp_robot.sim.hand_rules.impossible_grasp`) is an
    ``impossible_grasp``, whatever the object did. Otherwise it is a success when the object is
    at least ``min_lift_m`` above its rest height at the end of the lift and still after the
    hold, ``missed`` if the fingers closed on nothing, and ``slipped`` if they held it but it did
    not stay up.

    Args:
        lift_at_end_m: Object height above rest at the end of the lift [m] (NaN: not reached).
        lift_after_hold_m: The same after the hold [m].
        width_after_close_m: Finger width when the gripper stopped closing [m].
        collision: The first hand-table contact, if any.
        min_lift_m: Lift that counts as success [m].
        min_width_m: Finger width above which something is between the fingers [m].
        hand: The fingers' widest opening and deepest sink up to the end of the hold (``None``:
            not measured).

    Returns:
        ``(status, reason, detail)``.
    """

    def cm(value: float) -> str:
        return "n/a" if math.isnan(value) else f"{value * 100:.1f} cm"

    if collision:
        return Status.FAILURE, Reason.COLLISION, f"the hand hit the table ({collision}); lift {cm(lift_after_hold_m)}"
    violation = impossible_grasp(hand, width_after_close_m) if hand is not None else None
    if violation is not None:
        return Status.FAILURE, Reason.IMPOSSIBLE_GRASP, f"{violation}; lift {cm(lift_after_hold_m)}"
    lifted = lift_at_end_m >= min_lift_m and lift_after_hold_m >= min_lift_m
    if lifted:
        return (
            Status.SUCCESS,
            Reason.LIFTED,
            f"lifted {cm(lift_at_end_m)}, {cm(lift_after_hold_m)} after the hold; fingers at {width_after_close_m * 1000:.1f} mm",
        )
    if not width_after_close_m > min_width_m:
        return Status.FAILURE, Reason.MISSED, f"the fingers closed on nothing ({width_after_close_m * 1000:.1f} mm)"
    return (
        Status.FAILURE,
        Reason.SLIPPED,
        (
            f"the fingers closed at {width_after_close_m * 1000:.1f} mm but the object was {cm(lift_at_end_m)} up after the "
            f"lift and {cm(lift_after_hold_m)} after the hold (needs {cm(min_lift_m)})"
        ),
    )
