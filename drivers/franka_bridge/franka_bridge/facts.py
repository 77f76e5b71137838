"""Facts about the Franka arms and the Franka Hand: the one home of every number both sides use.

The bridge is the lower layer: the application (``rtgrasp_robot``) reads its joint limits,
gripper opening, grasp forces, finger speed and TCP offset from here and keeps no copy
(``tests/franka_bridge/test_facts.py`` holds the two in agreement). Nothing here imports more
than numpy.

Sources:

- Joint limits: Franka Control Interface documentation, "Robot and interface specifications"
  (frankarobotics.github.io/docs/control_parameters.html), the tables "Limits for Panda" and
  "Limits for Franka Research 3"; per joint, joints 1 to 7.
- Franka Hand: an 80 mm stroke (40 mm per finger), a grasping force of 70 N continuous and
  140 N at most, and 50 mm/s per finger, as franky-sim, the FR3 simulator this project is
  tested against, encodes Franka's figures (``franky_sim/constants.py``:
  ``FRANKA_HAND_MAX_WIDTH = 0.08``, ``FRANKA_HAND_FORCE_LIMIT = 140.0``,
  ``FRANKA_HAND_VELOCITY_LIMIT = 0.05`` per finger, and 70 N as the force of its moves and
  homing). A grasp holds its force through the lift and the hold, so a grasp the application
  plans asks for the continuous force at most; the bridge refuses a command above the maximum.
- TCP: the Franka Hand's TCP is 0.1034 m along the flange's z, turned -pi/4 about it (Franka's
  ``franka_description``; frankik's ``FrankaHandTCPOffset`` is the same transform). The
  application's kinematic model takes it from each robot's URDF, and a test checks the two agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

_LIMIT_ARRAYS = ("q_min_rad", "q_max_rad", "dq_max_rad_s", "ddq_max_rad_s2", "dddq_max_rad_s3")


@dataclass(frozen=True)
class Limits:
    """Per-joint limits of one robot model.

    Attributes:
        q_min_rad: Lower position limits (7,) [rad].
        q_max_rad: Upper position limits (7,) [rad].
        dq_max_rad_s: Velocity limits (7,) [rad/s].
        ddq_max_rad_s2: Acceleration limits (7,) [rad/s^2].
        dddq_max_rad_s3: Jerk limits (7,) [rad/s^3].
        source: Where the numbers come from.
    """

    q_min_rad: NDArray[np.float64]
    q_max_rad: NDArray[np.float64]
    dq_max_rad_s: NDArray[np.float64]
    ddq_max_rad_s2: NDArray[np.float64]
    dddq_max_rad_s3: NDArray[np.float64]
    source: str = ""

    def scaled(self, factor: float) -> Limits:
        """Velocity, acceleration and jerk limits times ``factor`` (positions unchanged).

        Raises:
            ValueError: ``factor`` is not in (0, 1].
        """
        if not 0.0 < factor <= 1.0:
            raise ValueError(f"speed factor must be in (0, 1], got {factor}")
        return Limits(
            self.q_min_rad,
            self.q_max_rad,
            self.dq_max_rad_s * factor,
            self.ddq_max_rad_s2 * factor,
            self.dddq_max_rad_s3 * factor,
            f"{self.source}, scaled by {factor:g}",
        )

    def as_dict(self) -> dict[str, list[float]]:
        """The limit arrays as lists, for the handshake."""
        return {f.name: [float(v) for v in getattr(self, f.name)] for f in fields(self) if f.name in _LIMIT_ARRAYS}


def _limits(
    q_min_rad: list[float],
    q_max_rad: list[float],
    dq_max_rad_s: list[float],
    ddq_max_rad_s2: list[float],
    dddq_max_rad_s3: list[float],
    *,
    source: str,
) -> Limits:
    def array(row: list[float]) -> NDArray[np.float64]:
        return np.array(row, dtype=float)

    return Limits(array(q_min_rad), array(q_max_rad), array(dq_max_rad_s), array(ddq_max_rad_s2), array(dddq_max_rad_s3), source=source)


PANDA_LIMITS = _limits(
    [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973],
    [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
    [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100],
    [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0],
    [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0],
    source="Franka docs, control_parameters: Limits for Panda",
)

FR3_LIMITS = _limits(
    [-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159],
    [2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159],
    [2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26],
    [10.0] * 7,
    [5000.0] * 7,
    source="Franka docs, control_parameters: Limits for Franka Research 3",
)


@dataclass(frozen=True, kw_only=True)
class HandFacts:
    """The parallel gripper on the flange.

    Attributes:
        max_width_m: Opening with both fingers fully out [m].
        continuous_force_n: Grasp force the hand may hold indefinitely [N].
        max_force_n: Largest grasp force the hand accepts [N].
        max_speed_m_s: Fastest change of the opening width (both fingers together) [m/s].
        flange_z_tcp_m: TCP distance from the flange along the flange's z [m].
        flange_yaw_tcp_rad: TCP rotation about the flange's z [rad].
    """

    max_width_m: float
    continuous_force_n: float
    max_force_n: float
    max_speed_m_s: float
    flange_z_tcp_m: float
    flange_yaw_tcp_rad: float

    @property
    def finger_travel_m(self) -> float:
        """How far each finger moves out from closed [m]."""
        return self.max_width_m / 2

    def flange_T_tcp(self) -> NDArray[np.float64]:
        """The TCP in the flange frame (4x4) [m]."""
        c, s = math.cos(self.flange_yaw_tcp_rad), math.sin(self.flange_yaw_tcp_rad)
        transform = np.eye(4)
        transform[:2, :2] = [[c, -s], [s, c]]
        transform[2, 3] = self.flange_z_tcp_m
        return transform


FRANKA_HAND = HandFacts(
    max_width_m=0.08,
    continuous_force_n=70.0,
    max_force_n=140.0,
    max_speed_m_s=0.1,
    flange_z_tcp_m=0.1034,
    flange_yaw_tcp_rad=-math.pi / 4,
)


@dataclass(frozen=True)
class RobotFacts:
    """Everything the bridge and the application know about one robot model.

    Attributes:
        model: ``"panda"`` or ``"fr3"``.
        limits: Its published joint limits.
        hand: The gripper it carries.
    """

    model: str
    limits: Limits
    hand: HandFacts


FACTS_BY_MODEL = {
    "panda": RobotFacts("panda", PANDA_LIMITS, FRANKA_HAND),
    "fr3": RobotFacts("fr3", FR3_LIMITS, FRANKA_HAND),
}
LIMITS_BY_MODEL = {model: facts.limits for model, facts in FACTS_BY_MODEL.items()}
"""Franka's published limits per model (the handshake and the plan check use these)."""
