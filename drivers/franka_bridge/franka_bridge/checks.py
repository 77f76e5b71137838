"""The plan check the bridge runs before any motion: the same rules as the application's
``rtgrasp_robot.planning.validation.check_limits`` (a test keeps the two in agreement), without
importing the application.

Positions are differentiated at the 1 kHz control period with the robot at rest before the first
and after the last sample, as the controller sees them, and compared with the robot's limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from franka_bridge.protocol import ErrorCode

LIMIT_RTOL = 1e-6
START_TOLERANCE_RAD = 1e-3
TRACKING_TOLERANCE_RAD = 0.05


@dataclass(frozen=True)
class Limits:
    """Per-joint limits of one robot model.

    Attributes:
        q_min_rad: Lower position limits (7,) [rad].
        q_max_rad: Upper position limits (7,) [rad].
        dq_max_rad_s: Velocity limits (7,) [rad/s].
        ddq_max_rad_s2: Acceleration limits (7,) [rad/s^2].
        dddq_max_rad_s3: Jerk limits (7,) [rad/s^3].
    """

    q_min_rad: NDArray[np.float64]
    q_max_rad: NDArray[np.float64]
    dq_max_rad_s: NDArray[np.float64]
    ddq_max_rad_s2: NDArray[np.float64]
    dddq_max_rad_s3: NDArray[np.float64]

    def as_dict(self) -> dict[str, list[float]]:
        """The limits as lists, for the handshake."""
        return {name: [float(v) for v in getattr(self, name)] for name in self.__dataclass_fields__}


def _limits(*rows: list[float]) -> Limits:
    return Limits(*(np.array(row, dtype=float) for row in rows))


LIMITS_BY_MODEL = {
    "panda": _limits(
        [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973],
        [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
        [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100],
        [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0],
        [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0],
    ),
    "fr3": _limits(
        [-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159],
        [2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159],
        [2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26],
        [10.0] * 7,
        [5000.0] * 7,
    ),
}
"""Franka's published limits (docs, control_parameters), the same numbers as the application's."""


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
    below = np.argwhere(q < limits.q_min_rad - 1e-9)
    above = np.argwhere(q > limits.q_max_rad + 1e-9)
    candidates = []
    for hits, bound in ((below, limits.q_min_rad), (above, limits.q_max_rad)):
        if len(hits):
            k, j = hits[0]
            candidates.append((k * dt_s, f"joint {j + 1} position {q[k, j]:.4g} rad beyond {bound[j]:.4g} rad at t={k * dt_s:.3f} s"))
    dq, ddq, dddq = derivatives(q, dt_s)
    times = np.clip((np.arange(len(dq)) - 2) * dt_s, 0.0, (len(q) - 1) * dt_s)
    for name, unit, values, bound in (
        ("velocity", "rad/s", dq, limits.dq_max_rad_s),
        ("acceleration", "rad/s^2", ddq, limits.ddq_max_rad_s2),
        ("jerk", "rad/s^3", dddq, limits.dddq_max_rad_s3),
    ):
        over = np.argwhere(np.abs(values) > bound * (1 + LIMIT_RTOL))
        if len(over):
            k, j = over[0]
            candidates.append(
                (float(times[k]), f"joint {j + 1} {name} {values[k, j]:.4g} {unit} exceeds {bound[j]:.4g} {unit} at t={times[k]:.3f} s")
            )
    if candidates:
        raise CheckFailed(ErrorCode.REJECTED_LIMIT, min(candidates, key=lambda c: c[0])[1])
