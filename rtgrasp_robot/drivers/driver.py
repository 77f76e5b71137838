"""The driver interface: execute checked joint trajectories and operate the gripper."""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from franka_bridge.facts import FRANKA_HAND
from numpy.typing import NDArray

from rtgrasp_robot.config.loader import BackendConfig
from rtgrasp_robot.device import Device
from rtgrasp_robot.errors import DriverError, DriverNotConnectedError, GripperCommandError

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.planning.trajectory import JointTrajectory
    from rtgrasp_robot.sim import World


@dataclass(frozen=True, kw_only=True)
class DriverConfig(BackendConfig):
    """Settings shared by every driver backend."""

    kind = "driver"

    @property
    def simulated(self) -> bool:
        """The driver acts in a simulated world (known before anything is built)."""
        return False

    def make_world(self, context_without_world: BuildContext) -> World | None:
        """The simulated world this driver acts in, or ``None`` for real hardware."""
        return None


@dataclass(frozen=True)
class ExecutionRecord:
    """What the robot did during one trajectory.

    Attributes:
        name: The trajectory's name.
        robot_time_s: Robot clock at each sample [s].
        q_rad: Measured joint positions at each sample (N, 7) [rad].
        completed: False when the motion was stopped early.
    """

    name: str
    robot_time_s: NDArray[np.float64]
    q_rad: NDArray[np.float64]
    completed: bool


@dataclass(frozen=True)
class RecoveryResult:
    """What a driver's error recovery did.

    Attributes:
        relaxed_rad: How far the held command was moved onto the measured joint positions,
            at the joint where that was largest [rad]; 0 when the arm was where it was held.
        joint: That joint, 1 to 7 (0 when nothing moved).
    """

    relaxed_rad: float
    joint: int

    def __str__(self) -> str:
        if self.joint == 0:
            return "the arm was where it was held"
        return f"the hold moved {self.relaxed_rad:.4g} rad at joint {self.joint} onto where the arm was pushed"


@dataclass(frozen=True)
class GripperEvent:
    """A gripper action and its result.

    Attributes:
        action: ``"move"``, ``"grasp"`` or ``"open"``.
        start_time_s: Robot clock when it began [s].
        end_time_s: Robot clock when it finished [s].
        width_m: Finger width afterwards [m].
        success: For ``grasp``: libfranka's verdict (width within tolerance of the target).
    """

    action: str
    start_time_s: float
    end_time_s: float
    width_m: float
    success: bool


class Driver(Device):
    """A Franka arm with its gripper. Use as a context manager, or call :meth:`connect` first.

    Drivers run :class:`~rtgrasp_robot.planning.plan_checker.PlanChecker` on every trajectory before
    moving (measured start state, limits, collisions, workspace) and refuse it when a check
    fails, as libfranka would for the limits.

    The gripper commands are template methods: :meth:`gripper_move` and :meth:`gripper_grasp`
    check the arguments and the connection here, once for every backend, and only then call the
    backend's :meth:`_gripper_move` and :meth:`_gripper_grasp`, which a backend implements (and
    the public two, never).
    """

    name = "driver"
    simulated = False
    max_width_m = FRANKA_HAND.max_width_m
    """The gripper's full opening [m]."""

    not_connected_error = DriverNotConnectedError

    @property
    @abc.abstractmethod
    def q_rad(self) -> NDArray[np.float64]:
        """The measured joint positions (7,) [rad]."""

    @property
    def q_measured_rad(self) -> NDArray[np.float64]:
        """The measured joint positions (7,) [rad]; :attr:`q_rad` is the position the arm holds,
        which contact can push it off."""
        return self.q_rad

    @property
    def fault(self) -> str | None:
        """The robot's error that has not been cleared (a reflex), or ``None``."""
        return None

    def settle(self, timeout_s: float = 2.0) -> NDArray[np.float64]:
        """Wait until the arm stops moving, for at most ``timeout_s`` [s]; returns the measured q (7,) [rad]."""
        return self.q_measured_rad

    def recover(self) -> RecoveryResult:
        """Clear a reflex or controller error and move the hold onto the measured state.

        Raises:
            DriverError: The driver or the robot cannot recover (or does not allow it).
        """
        raise DriverError(f"the {self.name} driver has no error recovery")

    @property
    @abc.abstractmethod
    def robot_time_s(self) -> float:
        """The robot's clock [s]."""

    @property
    @abc.abstractmethod
    def gripper_width_m(self) -> float:
        """The measured finger width [m]."""

    @abc.abstractmethod
    def execute(self, trajectory: JointTrajectory) -> ExecutionRecord:
        """Check and follow a joint trajectory.

        Raises:
            TrajectoryRejectedError: The trajectory fails the limit or start checks; the robot
                did not move.
            MotionStoppedError: :meth:`stop` interrupted it.
        """

    @abc.abstractmethod
    def stop(self) -> ExecutionRecord | None:
        """Bring the arm to rest within its limits, from wherever it is."""

    @abc.abstractmethod
    def wait(self, duration_s: float) -> None:
        """Hold still for ``duration_s`` [s]."""

    def gripper_move(self, width_m: float, speed_m_s: float = FRANKA_HAND.max_speed_m_s) -> GripperEvent:
        """Move the fingers to ``width_m`` [m] at ``speed_m_s`` [m/s].

        The arguments and the connection are checked here, for every backend, before
        :meth:`_gripper_move` acts.

        Raises:
            GripperCommandError: ``width_m`` outside ``[0, max_width_m]`` or ``speed_m_s`` not positive.
            DriverNotConnectedError: Before :meth:`connect`.
        """
        self._check_width(width_m)
        self._check_positive("speed_m_s", speed_m_s, "m/s")
        self._require_connected()
        return self._gripper_move(width_m, speed_m_s)

    def gripper_grasp(
        self,
        width_m: float,
        force_n: float,
        *,
        speed_m_s: float = FRANKA_HAND.max_speed_m_s,
        epsilon_inner_m: float = 0.005,
        epsilon_outer_m: float = FRANKA_HAND.max_width_m,
    ) -> GripperEvent:
        """Close on an object with ``force_n`` [N]; succeeds when the final width lies within
        ``[width - epsilon_inner, width + epsilon_outer]`` (libfranka's semantics).

        The arguments and the connection are checked here, for every backend, before
        :meth:`_gripper_grasp` acts.

        Raises:
            GripperCommandError: ``width_m`` outside ``[0, max_width_m]``, ``force_n`` or
                ``speed_m_s`` not positive, or a negative tolerance.
            DriverNotConnectedError: Before :meth:`connect`.
        """
        self._check_width(width_m)
        self._check_positive("force_n", force_n, "N")
        self._check_positive("speed_m_s", speed_m_s, "m/s")
        for argument, value in (("epsilon_inner_m", epsilon_inner_m), ("epsilon_outer_m", epsilon_outer_m)):
            if not value >= 0.0:  # also NaN
                raise GripperCommandError(argument, value, "at least 0 m")
        self._require_connected()
        return self._gripper_grasp(width_m, force_n, speed_m_s, epsilon_inner_m, epsilon_outer_m)

    def _check_width(self, width_m: float) -> None:
        if not 0.0 <= width_m <= self.max_width_m:  # also NaN
            raise GripperCommandError("width_m", width_m, f"within [0, {self.max_width_m:g}] m")

    @staticmethod
    def _check_positive(argument: str, value: float, unit: str) -> None:
        if not value > 0.0:  # also NaN
            raise GripperCommandError(argument, value, f"above 0 {unit}")

    @abc.abstractmethod
    def _gripper_move(self, width_m: float, speed_m_s: float) -> GripperEvent:
        """The backend's move of the fingers to ``width_m`` [m] at ``speed_m_s`` [m/s]; the
        arguments and the connection are already checked."""

    @abc.abstractmethod
    def _gripper_grasp(
        self, width_m: float, force_n: float, speed_m_s: float, epsilon_inner_m: float, epsilon_outer_m: float
    ) -> GripperEvent:
        """The backend's grasp (see :meth:`gripper_grasp`); the arguments and the connection are already checked."""
