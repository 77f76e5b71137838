"""The Panda (FER, system 4.x) through panda-py: libfranka 0.9.2, robot server version 5.

The ``panda-python`` wheel bundles libfranka 0.9.2, which predates libfranka's active control
(``startJointPositionControl``, 0.10): the 1 kHz loop is libfranka's own and calls back into
Python. :meth:`PandaPyBackend.run_joint_position_control` therefore hands the bridge's cycle to
``Robot.control_joint_position`` as its motion generator callback: each robot state goes to the
cycle and the cycle's positions go back as that tick's ``JointPositions``, in the thread that
started the motion (the one libfranka raises to real-time priority).

libfranka's rate limiter and low-pass filter are off, as in libfranka's active control that
pylibfranka uses: the bridge checks every trajectory against the model's limits and brakes with
Ruckig inside them, and the recorded commands are then what the robot received.

panda-py keeps the GIL for the whole ``control_joint_position`` call, also while libfranka waits
for the next state (its binding says so): the other bridge threads (replies, heartbeats, the state
stream) run only when the callback's Python code hands the GIL over at the interpreter's switch
interval, which ``franka_bridge.__main__`` sets to 0.2 ms. Its gripper releases the GIL in
``homing``/``move``/``grasp`` but not in ``read_once``, so the gripper runs in a child process by
default, as the pylibfranka backend's does.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

from franka_bridge.backend import (
    COMPATIBILITY,
    Backend,
    BackendError,
    Cycle,
    LibfrankaDelegation,
    Sample,
    _GripperChild,
    libfranka_sample,
)

SDK_MODULE = "panda_py.libfranka"
NO_CUTOFF_HZ = 1000.0
"""libfranka's ``kMaxCutoffFrequency``: a cutoff at or above it turns the low-pass filter off."""
INSTALL_HINT = "pip install panda-python (>= 1.1; or the bridge's extra: pip install './drivers/franka_bridge[panda]')"


class GripperClient(Protocol):
    """A gripper owned elsewhere (a child process, or the calling thread)."""

    server_version: int

    def call(self, operation: str, *args: float) -> tuple[bool, float]:
        """Run ``"width"``, ``"homing"``, ``"move"`` or ``"grasp"``; returns (success, width [m])."""

    def close(self) -> None:
        """Release it."""


def _gripper_child(robot_ip: str) -> GripperClient:
    return _GripperChild(robot_ip, SDK_MODULE)


def sample_from_state(state: Any) -> Sample:
    """A :class:`Sample` from a ``panda_py.libfranka.RobotState``.

    Args:
        state: The robot state.

    Returns:
        The sample; the mode without libfranka's ``k`` prefix (``"Idle"``), as pylibfranka names it.
    """
    return libfranka_sample(state, state.robot_mode.name.removeprefix("k"))


class PandaPyBackend(LibfrankaDelegation, Backend):
    """A Panda with system 4.x through panda-py (libfranka 0.9.2).

    Args:
        robot_ip: The robot's address.
        enforce_realtime: Refuse to run without real-time scheduling (a PREEMPT_RT kernel).
        gripper_factory: Makes the gripper client from the robot's address; by default a child
            process owning ``panda_py.libfranka.Gripper``.
    """

    def __init__(
        self,
        robot_ip: str,
        *,
        enforce_realtime: bool,
        gripper_factory: Callable[[str], GripperClient] = _gripper_child,
    ) -> None:
        self.robot_ip = robot_ip
        self.enforce_realtime = enforce_realtime
        self._gripper_factory = gripper_factory
        self._panda_py: Any = None  # the module, imported by connect()
        self._robot: Any = None
        self._robot_server_version: int | None = None
        self._gripper: Any = None  # a GripperClient once connected

    def connect(self) -> None:
        """Connect to the arm, then the gripper; libfranka checks both server versions.

        Raises:
            BackendError: panda-py is missing (with the install hint), or the robot or gripper is
                unreachable or speaks another server version (with the compatibility matrix).
        """
        try:
            import panda_py
            from panda_py import libfranka
        except ImportError as error:
            raise BackendError(f"panda-py is not installed ({error}); {INSTALL_HINT}") from None
        if not hasattr(libfranka.Robot, "control_joint_position"):
            raise BackendError(
                f"panda-python {panda_py.__version__} has no joint-position control "
                f"(Robot.control_joint_position, panda-python >= 1.0); {INSTALL_HINT}"
            )
        self._panda_py = panda_py
        realtime = libfranka.RealtimeConfig.kEnforce if self.enforce_realtime else libfranka.RealtimeConfig.kIgnore
        where = f"the robot at {self.robot_ip} (panda-py {panda_py.__version__})"
        # panda-python >= 1.1 raises its own IncompatibleVersionError for libfranka's
        # IncompatibleVersionException; older wheels raise RuntimeError with libfranka's message.
        incompatible = getattr(panda_py, "IncompatibleVersionError", ())
        try:
            self._robot = libfranka.Robot(self.robot_ip, realtime_config=realtime)
        except incompatible as error:
            raise BackendError(f"incompatible robot server version {error.server_version} at {where}: {error}. {COMPATIBILITY}") from None
        # libfranka's other exceptions (network, real-time) reach Python as RuntimeError.
        except RuntimeError as error:
            raise BackendError(f"cannot connect to {where}: {error}. {COMPATIBILITY}") from None
        self._robot_server_version = int(self._robot.server_version())
        self._gripper = self._gripper_factory(self.robot_ip)

    def close(self) -> None:
        """Stop the gripper client."""
        if self._gripper is not None:
            self._gripper.close()

    def read_once(self) -> Sample:
        return sample_from_state(self._robot.read_once())

    def run_joint_position_control(self, cycle: Cycle) -> None:
        """Run one motion as libfranka 0.9's joint-position motion generator callback.

        Args:
            cycle: The bridge's control cycle, called once per robot state inside the loop.

        Raises:
            RuntimeError: libfranka's ControlException (a reflex) or NetworkException.
            Exception: What ``cycle`` raises; libfranka cancels the motion and rethrows it.
        """
        libfranka = self._panda_py.libfranka

        def callback(state: Any, period: Any) -> Any:
            q_rad, finished = cycle(sample_from_state(state), period.to_sec())
            command = libfranka.JointPositions(q_rad.tolist())
            command.motion_finished = finished
            return command

        self._robot.control_joint_position(
            callback,
            controller_mode=libfranka.ControllerMode.kJointImpedance,
            limit_rate=False,
            cutoff_frequency=NO_CUTOFF_HZ,
        )

    @property
    def versions(self) -> dict[str, object]:
        return {
            "sdk": "panda-py",
            "sdk_version": self._panda_py.__version__,
            "robot_server_version": self._robot_server_version,
            "gripper_server_version": self._gripper.server_version,
        }
