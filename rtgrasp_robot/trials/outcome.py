"""Trial outcomes and their reasons."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

SUCCESS = "success"
FAILURE = "failure"
ABORTED = "aborted"

LIFTED = "lifted"
CAPTURE_FAILED = "capture_failed"
NO_GRASP = "no_grasp"
UNPARSEABLE = "unparseable"
NO_DEPTH = "no_depth"
UNREACHABLE = "unreachable"
PLAN_REJECTED = "plan_rejected"
DRIVER_ERROR = "driver_error"
MISSED = "missed"
SLIPPED = "slipped"
COLLISION = "collision"
OPERATOR_REJECTED = "operator_rejected"
SKIPPED = "skipped"
INTERRUPTED = "interrupted"
CONNECTION_LOST = "connection_lost"
NOT_HOME = "not_home"
BACKEND_ERROR = "backend_error"


@dataclass
class TrialOutcome:
    """How a trial ended.

    Attributes:
        status: ``success``, ``failure`` or ``aborted``.
        reason: One of the reason constants of this module.
        detail: Human-readable explanation.
        gripper_width_m: Finger width after the lift, when the trial got that far [m].
        prediction: The predicted grasp (x, y, theta_rad, text), when there was one.
        grasp_base: The executed grasp (x_m, y_m, z_m, yaw_rad), when one was planned.
        durations_s: Time spent per stage [s].
    """

    status: str
    reason: str
    detail: str = ""
    gripper_width_m: float | None = None
    prediction: dict[str, Any] | None = None
    grasp_base: dict[str, float] | None = None
    durations_s: dict[str, float] = field(default_factory=dict)


def judge_simulated(
    *,
    lift_at_end_m: float,
    lift_after_hold_m: float,
    width_after_close_m: float,
    collision: str | None,
    min_lift_m: float,
    min_width_m: float,
) -> tuple[str, str, str]:
    """Decide a simulated trial from physical evidence.

    Success: the object is at least ``min_lift_m`` above its rest height at the end of the lift
    and still after the hold. Otherwise the reason is ``collision`` if the hand touched the table,
    ``missed`` if the fingers closed on nothing, and ``slipped`` if they held it but it did not
    stay up.

    Args:
        lift_at_end_m: Object height above rest at the end of the lift [m] (NaN: not reached).
        lift_after_hold_m: The same after the hold [m].
        width_after_close_m: Finger width when the gripper stopped closing [m].
        collision: The first hand-table contact, if any.
        min_lift_m: Lift that counts as success [m].
        min_width_m: Finger width above which something is between the fingers [m].

    Returns:
        ``(status, reason, detail)``.
    """
    def cm(value: float) -> str:
        return "n/a" if math.isnan(value) else f"{value * 100:.1f} cm"

    lifted = lift_at_end_m >= min_lift_m and lift_after_hold_m >= min_lift_m
    if lifted:
        return SUCCESS, LIFTED, f"lifted {cm(lift_at_end_m)}, {cm(lift_after_hold_m)} after the hold; fingers at {width_after_close_m * 1000:.1f} mm"
    if collision:
        return FAILURE, COLLISION, f"the hand hit the table ({collision}); lift {cm(lift_after_hold_m)}"
    if not width_after_close_m > min_width_m:
        return FAILURE, MISSED, f"the fingers closed on nothing ({width_after_close_m * 1000:.1f} mm)"
    return FAILURE, SLIPPED, (
        f"the fingers closed at {width_after_close_m * 1000:.1f} mm but the object was {cm(lift_at_end_m)} up after the "
        f"lift and {cm(lift_after_hold_m)} after the hold (needs {cm(min_lift_m)})"
    )
