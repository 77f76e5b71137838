"""Trial outcomes and their reasons."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

SUCCESS = "success"
FAILURE = "failure"
ABORTED = "aborted"

LIFTED = "lifted"
CAPTURE_FAILED = "capture_failed"
NO_GRASP = "no_grasp"
NO_DEPTH = "no_depth"
UNREACHABLE = "unreachable"
PLAN_REJECTED = "plan_rejected"
DRIVER_ERROR = "driver_error"
EMPTY_GRASP = "empty_grasp"
OPERATOR_REJECTED = "operator_rejected"
INTERRUPTED = "interrupted"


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
