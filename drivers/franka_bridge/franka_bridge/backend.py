"""The robot SDK behind the bridge: one abstract base, one implementation per SDK.

:class:`PylibfrankaBackend` drives an FR3 (libfranka >= 0.18, robot server version 10) here;
:class:`franka_bridge.panda_py_backend.PandaPyBackend` drives a Panda with system 4.x (libfranka
0.9.2 inside the panda-python wheel, server version 5). See the compatibility matrix in
``drivers/README.md``.
"""

from __future__ import annotations

import abc
import importlib
import multiprocessing
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from franka_bridge.robot_urdf import fetch_robot_urdf

COMPATIBILITY = (
    "libfranka compatibility: Panda (FER, system 4.x) needs libfranka 0.9.x (robot server version 5, "
    "e.g. the panda-python wheel); Franka Research 3 needs libfranka >= 0.18 (robot server version 10, pylibfranka)"
)


class BackendError(Exception):
    """The SDK refused or failed a command; the message is the SDK's."""


@dataclass(frozen=True)
class Sample:
    """One robot state.

    Attributes:
        time_s: Robot clock [s].
        q_rad: Measured joint positions (7,) [rad].
        dq_rad_s: Measured joint velocities (7,) [rad/s].
        q_desired_rad: The position the robot was last commanded to hold (7,) [rad] (libfranka q_d).
        base_T_tcp: TCP pose in the base frame, 4x4 column-major as 16 floats (libfranka O_T_EE).
        mode: Robot mode (``"Idle"``, ``"Move"``, ``"Reflex"``, ...).
    """

    time_s: float
    q_rad: NDArray[np.float64]
    dq_rad_s: NDArray[np.float64]
    q_desired_rad: NDArray[np.float64]
    base_T_tcp: tuple[float, ...]
    mode: str


Cycle = Callable[[Sample, float], tuple[NDArray[np.float64], bool]]
"""One control cycle: called with the robot state and the time since the previous one [s], returns
the joint positions to command (7,) [rad] and whether the motion ends with that command."""


def libfranka_sample(state, mode: str) -> Sample:
    """A :class:`Sample` from a libfranka ``RobotState`` of either SDK's bindings.

    Args:
        state: The robot state (its fields are libfranka's in both SDKs).
        mode: The robot mode's name, as each SDK spells it after normalising (``"Idle"``).
    """
    return Sample(
        time_s=state.time.to_sec(),
        q_rad=np.array(state.q),
        dq_rad_s=np.array(state.dq),
        q_desired_rad=np.array(state.q_d),
        base_T_tcp=tuple(state.O_T_EE),
        mode=mode,
    )


class ControlSession(abc.ABC):
    """An active 1 kHz joint-position control loop."""

    @abc.abstractmethod
    def read(self) -> tuple[Sample, float]:
        """Block until the next robot state; returns it and the time since the previous one [s]."""

    @abc.abstractmethod
    def write(self, q_rad: NDArray[np.float64], finished: bool) -> None:
        """Command joint positions (7,) [rad]; ``finished`` ends the motion after this cycle."""


class Backend(abc.ABC):
    """A Franka arm and gripper through one SDK.

    Attributes:
        urdf: The URDF the robot serves (libfranka >= 0.15), after :meth:`connect`, or ``None``.
        urdf_note: Why there is none.
    """

    urdf: str | None = None
    urdf_note: str = "this backend does not ask the robot for its URDF"

    @abc.abstractmethod
    def connect(self) -> None:
        """Connect to the robot and gripper; checks the server versions.

        Raises:
            BackendError: Unreachable, or an incompatible server version (with the matrix).
        """

    @abc.abstractmethod
    def read_once(self) -> Sample:
        """The current state while no motion runs."""

    def start_joint_position_control(self) -> ControlSession:
        """Start a joint-position motion (libfranka >= 0.10 active control: the caller reads and writes).

        Raises:
            NotImplementedError: The SDK has callback control only and overrides
                :meth:`run_joint_position_control` instead.
        """
        raise NotImplementedError(f"{type(self).__name__} has callback control only; use run_joint_position_control")

    def run_joint_position_control(self, cycle: Cycle) -> None:
        """Run one joint-position motion inside the SDK's 1 kHz loop.

        ``cycle`` is called once per robot state, from inside the loop, and what it returns is
        commanded in that cycle; the motion ends after the cycle that returns ``finished``. This
        default drives :meth:`start_joint_position_control`'s read/write session; an SDK with
        callback control only (libfranka 0.9) overrides it and calls ``cycle`` from its callback.

        Args:
            cycle: The bridge's control cycle.

        Raises:
            Exception: The SDK's error (a reflex, a network error) or ``cycle``'s; the motion has
                ended.
        """
        session = self.start_joint_position_control()
        while True:
            sample, period_s = session.read()
            q_rad, finished = cycle(sample, period_s)
            session.write(q_rad, finished)
            if finished:
                return

    def close(self) -> None:
        """Release the SDK's resources."""

    @abc.abstractmethod
    def recover(self) -> None:
        """Clear a reflex (libfranka automatic error recovery)."""

    @abc.abstractmethod
    def gripper_width_m(self) -> float:
        """The measured finger width [m]."""

    @abc.abstractmethod
    def gripper_homing(self) -> tuple[bool, float]:
        """Calibrate the fingers; returns (success, settled width [m])."""

    @abc.abstractmethod
    def gripper_move(self, width_m: float, speed_m_s: float) -> tuple[bool, float]:
        """Move the fingers to ``width_m`` [m]; returns (success, settled width [m])."""

    @abc.abstractmethod
    def gripper_grasp(
        self, width_m: float, speed_m_s: float, force_n: float, epsilon_inner_m: float, epsilon_outer_m: float
    ) -> tuple[bool, float]:
        """Grasp; success when the final width is within the tolerances (libfranka's semantics), and the width [m]."""

    @property
    @abc.abstractmethod
    def versions(self) -> dict[str, object]:
        """SDK and server versions, for the handshake."""


GRIPPER_SETTLE_PERIOD_S = 0.01
GRIPPER_SETTLE_TOLERANCE_M = 1e-4
GRIPPER_SETTLE_TIMEOUT_S = 2.0


def _settled_width(gripper) -> float:
    """Read the width until it stops changing: a returned command may report a stale width."""
    previous = gripper.read_once().width
    still = 0
    deadline = time.monotonic() + GRIPPER_SETTLE_TIMEOUT_S
    while still < 3 and time.monotonic() < deadline:
        time.sleep(GRIPPER_SETTLE_PERIOD_S)
        width = gripper.read_once().width
        still = still + 1 if abs(width - previous) < GRIPPER_SETTLE_TOLERANCE_M else 0
        previous = width
    return float(previous)


def _gripper_operation(gripper, operation: str, args: tuple[float, ...]) -> tuple[bool, float]:
    """Run one gripper operation on a libfranka ``Gripper`` (pylibfranka's or panda-py's).

    Returns:
        (success, settled width [m]); for ``"width"``, (True, the measured width [m]).

    Raises:
        BackendError: An unknown operation.
    """
    if operation == "width":
        return True, float(gripper.read_once().width)
    if operation == "homing":
        return bool(gripper.homing()), _settled_width(gripper)
    if operation == "move":
        return bool(gripper.move(*args)), _settled_width(gripper)
    if operation == "grasp":
        return bool(gripper.grasp(*args)), _settled_width(gripper)
    raise BackendError(f"unknown gripper operation {operation!r}")


def _gripper_connect_error(robot_ip: str, message: str) -> BackendError:
    return BackendError(f"cannot connect to the gripper at {robot_ip}: {message}. {COMPATIBILITY}")


def _gripper_process(robot_ip: str, connection, sdk_module: str) -> None:
    """Own the SDK's ``Gripper`` in a child process: its blocking calls (all of pylibfranka's,
    panda-py's ``read_once``) hold the GIL, and they must not freeze the control loop or the
    state stream."""
    try:
        gripper = importlib.import_module(sdk_module).Gripper(robot_ip)
        connection.send(("ok", int(gripper.server_version())))
    except Exception as error:  # noqa: BLE001 - sent to the parent, which reports it
        connection.send(("error", str(error)))
        return
    while True:
        try:
            operation, args = connection.recv()
        except EOFError:
            return
        try:
            connection.send(("ok", _gripper_operation(gripper, operation, args)))
        except Exception as error:  # noqa: BLE001 - the SDK's gripper exceptions, sent to the parent
            connection.send(("error", f"{type(error).__name__}: {error}"))


class _GripperChild:
    """The parent's end of :func:`_gripper_process`; one call at a time.

    Args:
        robot_ip: The robot's address.
        sdk_module: The module whose ``Gripper`` the child imports (``"pylibfranka"``,
            ``"panda_py.libfranka"``).
    """

    def __init__(self, robot_ip: str, sdk_module: str = "pylibfranka") -> None:
        context = multiprocessing.get_context("spawn")
        self._connection, child_end = context.Pipe()
        self._process = context.Process(
            target=_gripper_process, args=(robot_ip, child_end, sdk_module), name="franka-bridge-gripper", daemon=True
        )
        self._process.start()
        self._lock = threading.Lock()
        if not self._connection.poll(30.0):
            self.close()
            raise BackendError(f"the gripper at {robot_ip} did not answer within 30 s")
        status, value = self._connection.recv()
        if status != "ok":
            self.close()
            raise _gripper_connect_error(robot_ip, value)
        self.server_version = value

    def call(self, operation: str, *args: float):
        with self._lock:
            self._connection.send((operation, args))
            status, value = self._connection.recv()
        if status != "ok":
            raise BackendError(value)
        return value

    def close(self) -> None:
        self._connection.close()
        self._process.join(timeout=2.0)
        if self._process.is_alive():
            self._process.kill()


class GripperInThread:
    """The SDK's ``Gripper`` called in the caller's thread (the bridge's gripper thread); the same
    interface as the child process.

    Right only for an SDK whose every blocking gripper call releases the GIL; panda-py's
    ``Gripper.read_once`` does not, so the bridge runs the gripper in a child process and the tests
    pass this one (a fake SDK cannot cross into a spawned process).

    Args:
        robot_ip: The robot's address.
        sdk_module: The module whose ``Gripper`` to use.

    Raises:
        BackendError: The gripper is unreachable or speaks another server version.
    """

    def __init__(self, robot_ip: str, sdk_module: str) -> None:
        try:
            self._gripper = importlib.import_module(sdk_module).Gripper(robot_ip)
            self.server_version = int(self._gripper.server_version())
        except RuntimeError as error:  # libfranka's exceptions reach Python as RuntimeError
            raise _gripper_connect_error(robot_ip, str(error)) from None
        self._lock = threading.Lock()

    def call(self, operation: str, *args: float):
        with self._lock:
            try:
                return _gripper_operation(self._gripper, operation, args)
            except RuntimeError as error:  # the SDK's gripper exceptions, as the child reports them
                raise BackendError(f"{type(error).__name__}: {error}") from None

    def close(self) -> None:
        """Nothing to release."""


class LibfrankaDelegation:
    """What both SDKs do alike: libfranka's error recovery on ``self._robot``, and the gripper
    calls through ``self._gripper`` (a :class:`_GripperChild` or :class:`GripperInThread`)."""

    _robot: Any = None
    """The SDK's ``Robot`` once connected (pylibfranka's or panda-py's libfranka: two APIs, so Any)."""
    _gripper: Any = None
    """A :class:`_GripperChild` or :class:`GripperInThread` once connected."""

    def recover(self) -> None:
        self._robot.automatic_error_recovery()

    def gripper_width_m(self) -> float:
        return self._gripper.call("width")[1]

    def gripper_homing(self) -> tuple[bool, float]:
        return self._gripper.call("homing")

    def gripper_move(self, width_m: float, speed_m_s: float) -> tuple[bool, float]:
        return self._gripper.call("move", width_m, speed_m_s)

    def gripper_grasp(
        self, width_m: float, speed_m_s: float, force_n: float, epsilon_inner_m: float, epsilon_outer_m: float
    ) -> tuple[bool, float]:
        return self._gripper.call("grasp", width_m, speed_m_s, force_n, epsilon_inner_m, epsilon_outer_m)


class _PylibfrankaSession(ControlSession):
    def __init__(self, control, joint_positions_type) -> None:
        self._control = control
        self._joint_positions = joint_positions_type

    def read(self) -> tuple[Sample, float]:
        state, period = self._control.readOnce()
        return PylibfrankaBackend.sample(state), period.to_sec()

    def write(self, q_rad: NDArray[np.float64], finished: bool) -> None:
        command = self._joint_positions(q_rad.tolist())
        command.motion_finished = finished
        self._control.writeOnce(command)


class PylibfrankaBackend(LibfrankaDelegation, Backend):
    """libfranka >= 0.18 through pylibfranka.

    Args:
        robot_ip: The robot's (or franky-sim's) address.
        enforce_realtime: Refuse to run without real-time scheduling (a PREEMPT_RT kernel).
    """

    def __init__(self, robot_ip: str, *, enforce_realtime: bool) -> None:
        self.robot_ip = robot_ip
        self.enforce_realtime = enforce_realtime
        self._robot: Any = None
        self._gripper: Any = None
        self._pylibfranka: Any = None  # the module, imported by connect()

    def connect(self) -> None:
        try:
            import pylibfranka
        except ImportError as error:
            raise BackendError(f"pylibfranka is not installed ({error}); pip install pylibfranka, or the bridge's own package") from None
        self._pylibfranka = pylibfranka
        # before the SDK connects: the robot serves one client at a time
        self.urdf, self.urdf_note = fetch_robot_urdf(self.robot_ip)
        config = pylibfranka.RealtimeConfig.kEnforce if self.enforce_realtime else pylibfranka.RealtimeConfig.kIgnore
        try:
            self._robot = pylibfranka.Robot(self.robot_ip, config)
        except Exception as error:  # noqa: BLE001 - pylibfranka's exceptions share no base we can name portably
            raise BackendError(f"cannot connect to the robot at {self.robot_ip}: {error}. {COMPATIBILITY}") from None
        self._gripper = _GripperChild(self.robot_ip)

    def close(self) -> None:
        """Stop the gripper process."""
        if self._gripper is not None:
            self._gripper.close()

    @staticmethod
    def sample(state) -> Sample:
        """A :class:`Sample` from a pylibfranka ``RobotState``."""
        return libfranka_sample(state, str(state.robot_mode).rsplit(".", 1)[-1])

    def read_once(self) -> Sample:
        return self.sample(self._robot.read_once())

    def start_joint_position_control(self) -> ControlSession:
        control = self._robot.start_joint_position_control(self._pylibfranka.ControllerMode.JointImpedance)
        return _PylibfrankaSession(control, self._pylibfranka.JointPositions)

    @property
    def versions(self) -> dict[str, object]:
        import importlib.metadata

        return {
            "sdk": "pylibfranka",
            "sdk_version": importlib.metadata.version("pylibfranka"),
            "gripper_server_version": self._gripper.server_version,
        }
