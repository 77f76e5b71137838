"""The plan check the bridge runs before any motion; the application's
``rtgrasp_robot.planning.trajectory_checks.check_limits`` runs the same :func:`first_limit_violation`.

Positions are differentiated at the 1 kHz control period with the robot at rest before the first
and after the last sample, as the controller sees them, and compared with the robot's limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from franka_bridge.facts import LIMITS_BY_MODEL, Limits
from franka_bridge.protocol import ErrorCode

__all__ = ["LIMITS_BY_MODEL", "CheckFailed", "LimitViolation", "Limits", "check_trajectory", "derivatives", "first_limit_violation"]

LIMIT_RTOL = 1e-6
START_TOLERANCE_RAD = 1e-3
TRACKING_TOLERANCE_RAD = 0.05


class CheckFailed(Exception):
    """A trajectory the bridge refuses; nothing moved.

    Attributes:
        code: ``REJECTED_SHAPE``, ``REJECTED_START`` or ``REJECTED_LIMIT``.
    """

    def __init__(self, code: ErrorCode, message: str) -> None:
        super().__init__(message)
        self.code = code


def derivatives(q_rad: NDArray, dt_s: float) -> tuple[NDArray, NDArray, NDArray]:
    """Backward differences of positions held at rest before and after.

    Returns:
        Velocity [rad/s], acceleration [rad/s^2] and jerk [rad/s^3], each (N + 3, dof).
    """
    padded = np.vstack([q_rad[:1]] * 3 + [q_rad] + [q_rad[-1:]] * 3)
    dq = np.diff(padded, axis=0) / dt_s
    ddq = np.diff(dq, axis=0) / dt_s
    dddq = np.diff(ddq, axis=0) / dt_s
    return dq[2:], ddq[1:], dddq


def check_trajectory(
    q_rad: NDArray,
    dt_s: float,
    limits: Limits,
    q_measured_rad: NDArray,
    *,
    q_desired_rad: NDArray | None = None,
    start_tolerance_rad: float = START_TOLERANCE_RAD,
    tracking_tolerance_rad: float = TRACKING_TOLERANCE_RAD,
) -> None:
    """Refuse a trajectory that is not finite, does not start at the robot's state, or breaks a limit.

    The first sample must continue the robot's last command (libfranka's ``q_d``) within
    ``start_tolerance_rad``, as libfranka demands of a motion generator, and lie within
    ``tracking_tolerance_rad`` of the measured ``q`` (an arm that has not caught up with its last
    command, or was pushed, does not start). Without ``q_desired_rad`` the measured ``q`` must
    satisfy the start tolerance.

    Args:
        q_rad: Commanded positions (N, 7) [rad], one per control cycle.
        dt_s: Sample period [s]; must be the 1 kHz control period.
        limits: The robot's limits.
        q_measured_rad: The measured configuration (7,) [rad].
        q_desired_rad: The last commanded configuration (7,) [rad], or ``None``.
        start_tolerance_rad: Accepted start discrepancy from the last command, per joint [rad].
        tracking_tolerance_rad: Accepted start discrepancy from the measured q, per joint [rad].

    Raises:
        CheckFailed: The first problem found, with its code.
    """
    q = np.asarray(q_rad, dtype=float)
    if q.ndim != 2 or q.shape[1] != len(limits.q_min_rad) or len(q) < 1:
        raise CheckFailed(ErrorCode.REJECTED_SHAPE, f"trajectory has shape {q.shape}; expected (N, {len(limits.q_min_rad)})")
    if abs(dt_s - 0.001) > 1e-12:
        raise CheckFailed(ErrorCode.REJECTED_SHAPE, f"trajectory is sampled every {dt_s * 1000:g} ms; the controller runs at 1 kHz")
    if not np.all(np.isfinite(q)):
        raise CheckFailed(ErrorCode.REJECTED_SHAPE, "trajectory contains non-finite positions")
    references = [("measured", q_measured_rad, tracking_tolerance_rad if q_desired_rad is not None else start_tolerance_rad)]
    if q_desired_rad is not None:
        references.insert(0, ("last commanded", q_desired_rad, start_tolerance_rad))
    for label, reference, tolerance in references:
        offset = np.abs(q[0] - np.asarray(reference, dtype=float))
        joint = int(np.argmax(offset))
        if offset[joint] > tolerance:
            raise CheckFailed(
                ErrorCode.REJECTED_START,
                f"trajectory starts {offset[joint]:.4g} rad from the {label} joint {joint + 1} (tolerance {tolerance:g} rad)",
            )
    violation = first_limit_violation(q, dt_s, limits)
    if violation is not None:
        raise CheckFailed(ErrorCode.REJECTED_LIMIT, violation.message())


@dataclass(frozen=True)
class LimitViolation:
    """The first sample of a trajectory that breaks a limit.

    Attributes:
        joint: Joint number, 1 to 7.
        quantity: ``"position"``, ``"velocity"``, ``"acceleration"`` or ``"jerk"``.
        value: The offending value [rad, rad/s, rad/s^2 or rad/s^3].
        bound: The limit it breaks, in the same unit.
        time_s: When, from the first sample [s].
    """

    joint: int
    quantity: str
    value: float
    bound: float
    time_s: float

    def message(self) -> str:
        """One line naming the joint, the limit, the value and the time."""
        if self.quantity == "position":
            return f"joint {self.joint} position {self.value:.4g} rad beyond {self.bound:.4g} rad at t={self.time_s:.3f} s"
        unit = _UNITS[self.quantity]
        return f"joint {self.joint} {self.quantity} {self.value:.4g} {unit} exceeds {self.bound:.4g} {unit} at t={self.time_s:.3f} s"


_UNITS = {"velocity": "rad/s", "acceleration": "rad/s^2", "jerk": "rad/s^3"}


def first_limit_violation(q_rad: NDArray, dt_s: float, limits: Limits) -> LimitViolation | None:
    """The earliest break of a position, velocity, acceleration or jerk limit, as libfranka sees it.

    Args:
        q_rad: Finite commanded positions (N, 7) [rad], one per sample.
        dt_s: Sample period [s].
        limits: The robot's (unscaled) limits.

    Returns:
        The first violation in time, or ``None`` when every sample is within the limits.
    """
    q = np.asarray(q_rad, dtype=float)
    candidates = []
    for mask, bound in ((q < limits.q_min_rad - 1e-9, limits.q_min_rad), (q > limits.q_max_rad + 1e-9, limits.q_max_rad)):
        if mask.any():
            k, j = np.argwhere(mask)[0]
            candidates.append(LimitViolation(int(j) + 1, "position", float(q[k, j]), float(bound[j]), float(k * dt_s)))
    dq, ddq, dddq = derivatives(q, dt_s)
    times = np.clip((np.arange(len(dq)) - 2) * dt_s, 0.0, (len(q) - 1) * dt_s)
    for quantity, values, bound in (
        ("velocity", dq, limits.dq_max_rad_s),
        ("acceleration", ddq, limits.ddq_max_rad_s2),
        ("jerk", dddq, limits.dddq_max_rad_s3),
    ):
        over = np.abs(values) > bound * (1 + LIMIT_RTOL)
        if over.any():
            k, j = np.argwhere(over)[0]
            candidates.append(LimitViolation(int(j) + 1, quantity, float(values[k, j]), float(bound[j]), float(times[k])))
    return min(candidates, key=lambda c: c.time_s) if candidates else None
