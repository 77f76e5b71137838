"""Joint limits of the Franka arms, from Franka's published tables.

Source: Franka Control Interface documentation, "Robot and interface specifications"
(frankarobotics.github.io/docs/control_parameters.html): the tables "Limits for Panda" and
"Limits for Franka Research 3". Values are per joint, joints 1 to 7.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import ConfigError


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits.

    Attributes:
        q_min_rad: Lower position limits [rad].
        q_max_rad: Upper position limits [rad].
        dq_max_rad_s: Velocity limits [rad/s].
        ddq_max_rad_s2: Acceleration limits [rad/s^2].
        dddq_max_rad_s3: Jerk limits [rad/s^3].
        source: Where the numbers come from.
    """

    q_min_rad: NDArray[np.float64]
    q_max_rad: NDArray[np.float64]
    dq_max_rad_s: NDArray[np.float64]
    ddq_max_rad_s2: NDArray[np.float64]
    dddq_max_rad_s3: NDArray[np.float64]
    source: str

    def scaled(self, factor: float) -> JointLimits:
        """Velocity, acceleration and jerk limits times ``factor`` (positions unchanged).

        Raises:
            ValueError: ``factor`` is not in (0, 1].
        """
        if not 0.0 < factor <= 1.0:
            raise ValueError(f"speed factor must be in (0, 1], got {factor}")
        return JointLimits(
            self.q_min_rad,
            self.q_max_rad,
            self.dq_max_rad_s * factor,
            self.ddq_max_rad_s2 * factor,
            self.dddq_max_rad_s3 * factor,
            f"{self.source}, scaled by {factor:g}",
        )


def _limits(q_min, q_max, dq, ddq, dddq, source) -> JointLimits:
    return JointLimits(*(np.array(v, dtype=float) for v in (q_min, q_max, dq, ddq, dddq)), source=source)


PANDA_LIMITS = _limits(
    [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973],
    [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
    [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100],
    [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0],
    [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0],
    "Franka docs, control_parameters: Limits for Panda",
)

FR3_LIMITS = _limits(
    [-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159],
    [2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159],
    [2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26],
    [10.0] * 7,
    [5000.0] * 7,
    "Franka docs, control_parameters: Limits for Franka Research 3",
)

_BY_MODEL = {"panda": PANDA_LIMITS, "fr3": FR3_LIMITS}


def limits_for(model: str) -> JointLimits:
    """The published limits of a robot model.

    Raises:
        ConfigError: Unknown model.
    """
    try:
        return _BY_MODEL[model]
    except KeyError:
        raise ConfigError("<robot>", "robot.model", f"unknown model {model!r}; choose panda or fr3") from None
