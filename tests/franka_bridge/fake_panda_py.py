"""A fake ``panda_py`` at the API boundary the bridge's PandaPyBackend uses.

Inspected: panda-python 1.1.1 from PyPI (``panda_python-1.1.1-cp311-cp311-manylinux_2_28_x86_64``,
which bundles ``libfranka.so.0.9.2``), through its stubs (``panda_py/__init__.pyi``,
``panda_py/libfranka.pyi``), ``panda_py/exceptions.py`` and the docstrings of the compiled
``panda_py.libfranka``. The fake has the same names, parameter names and defaults for what the
backend touches, and nothing else:

- ``panda_py.__version__``; ``panda_py.IncompatibleVersionError(server_version,
  library_version)``, a ``RuntimeError`` with those two attributes, raised by ``Robot`` and
  ``Gripper`` in place of libfranka's ``IncompatibleVersionException``;
- ``panda_py.libfranka.Robot(franka_address, realtime_config=RealtimeConfig.kIgnore,
  log_size=50)`` with ``read_once()``, ``server_version()``, ``automatic_error_recovery()`` and
  ``control_joint_position(motion_generator_callback,
  controller_mode=ControllerMode.kJointImpedance, limit_rate=True, cutoff_frequency=100.0)``,
  whose callback takes ``(RobotState, Duration)`` and returns ``JointPositions``;
- ``panda_py.libfranka.Gripper(franka_address)`` with ``homing()``, ``move(width, speed)``,
  ``grasp(width, speed, force, epsilon_inner=0.005, epsilon_outer=0.005)``, ``read_once()``
  and ``server_version()``;
- ``RobotState`` (``q``, ``dq``, ``q_d``, ``O_T_EE``, ``robot_mode``, ``time``),
  ``GripperState.width``, ``Duration(milliseconds)`` with ``to_sec()``/``to_msec()``,
  ``JointPositions(joint_positions)`` with ``q`` and ``motion_finished``, and the enums
  ``RealtimeConfig``, ``ControllerMode`` and ``RobotMode`` (members named ``kIdle`` etc.).

The fake robot is perfect: each commanded position is the next measured one, so a read after a
write returns it. :class:`FakeFranka` holds the robot's configuration and what it was sent.
"""

from __future__ import annotations

import ctypes
import enum
import time
import types
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tests.conftest import HOME_Q_RAD

PANDA_PY_VERSION = "1.1.1"
LIBRARY_SERVER_VERSION = 5
"""The robot server version libfranka 0.9.2 speaks."""
LIBRARY_GRIPPER_SERVER_VERSION = 3
START_TOLERANCE_RAD = 1e-6
MAX_CYCLES = 200_000
"""A motion longer than this [cycles] never got ``motion_finished``; the fake stops it."""
_LIBC_KEEPING_THE_GIL = ctypes.PyDLL(None)
"""libc through ctypes.PyDLL: its calls do not release the GIL."""


@dataclass
class FakeFranka:
    """The fake robot and gripper: configuration, state, and what the bridge sent.

    Attributes:
        server_version: The robot server version the fake arm speaks.
        connect_error: If set, the libfranka message ``Robot`` raises as ``RuntimeError`` (a
            network error, or what libfranka 0.9.2 says to franky-sim's server version 10).
        gripper_server_version: The gripper server version the fake gripper speaks.
        q_rad: Measured joint positions (7,) [rad].
        q_desired_rad: The last command (7,) [rad].
        late_cycles_ms: Control cycle index -> period libfranka reports for it [ms] (a late
            packet); 1 ms otherwise, 0 ms for the first.
        reflex_at_cycle: Raise libfranka's reflex ControlException at this cycle, if set.
        reflex_once: Only in the first motion that reaches ``reflex_at_cycle``.
        cycle_sleep_s: Wall-clock wait before each control cycle [s] (0: as fast as Python runs).
        gil_held_wait_s: A wait before each cycle that keeps the GIL [s], as panda-py's
            ``control_joint_position`` keeps it while libfranka waits for the next state.
        object_width_m: Width of an object between the fingers [m], if any.
        gripper_width_m: Finger width [m].
        commands: Every ``(q, motion_finished)`` the motion generator returned.
        control_calls: The keyword arguments of each ``control_joint_position`` call.
        gripper_calls: Every gripper command, as ``(name, *args)``.
        recoveries: How often ``automatic_error_recovery`` ran.
    """

    server_version: int = LIBRARY_SERVER_VERSION
    connect_error: str | None = None
    gripper_server_version: int = LIBRARY_GRIPPER_SERVER_VERSION
    q_rad: np.ndarray = field(default_factory=lambda: np.array(HOME_Q_RAD))
    q_desired_rad: np.ndarray = field(default_factory=lambda: np.array(HOME_Q_RAD))
    dq_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(7))
    mode: str = "kIdle"
    time_ms: int = 0
    late_cycles_ms: dict[int, int] = field(default_factory=dict)
    reflex_at_cycle: int | None = None
    reflex_once: bool = False
    cycle_sleep_s: float = 0.0
    gil_held_wait_s: float = 0.0
    object_width_m: float | None = None
    gripper_width_m: float = 0.08
    commands: list[tuple[list[float], bool]] = field(default_factory=list)
    control_calls: list[dict[str, Any]] = field(default_factory=list)
    gripper_calls: list[tuple[Any, ...]] = field(default_factory=list)
    recoveries: int = 0


def modules(world: FakeFranka) -> tuple[types.ModuleType, types.ModuleType]:
    """Fake ``panda_py`` and ``panda_py.libfranka`` modules backed by ``world``.

    Returns:
        (panda_py, panda_py.libfranka); put both into ``sys.modules``.
    """

    class IncompatibleVersionError(RuntimeError):
        def __init__(self, server_version: int, library_version: int) -> None:
            self.server_version = server_version
            self.library_version = library_version
            super().__init__(
                f"The robot speaks protocol version {server_version}, but this panda-py was "
                f"built with a libfranka that speaks version {library_version}."
            )

    class RealtimeConfig(enum.Enum):
        kEnforce = 0
        kIgnore = 1

    class ControllerMode(enum.Enum):
        kJointImpedance = 0
        kCartesianImpedance = 1

    RobotMode = enum.Enum(
        "RobotMode",
        "kOther kIdle kMove kGuiding kReflex kUserStopped kAutomaticErrorRecovery",
    )

    class Duration:
        def __init__(self, milliseconds: int = 0) -> None:
            self._ms = int(milliseconds)

        def to_sec(self) -> float:
            return self._ms / 1000.0

        def to_msec(self) -> int:
            return self._ms

    class JointPositions:
        def __init__(self, joint_positions: list[float]) -> None:
            if len(joint_positions) != 7:
                raise TypeError("JointPositions takes 7 joint positions")
            self.q = [float(value) for value in joint_positions]
            self.motion_finished = False

    class RobotState:
        def __init__(self) -> None:
            self.q = world.q_rad.tolist()
            self.dq = world.dq_rad_s.tolist()
            self.q_d = world.q_desired_rad.tolist()
            pose = np.eye(4)
            pose[:3, 3] = [0.3, 0.0, 0.5 + 0.01 * world.q_rad[0]]
            self.O_T_EE = pose.flatten(order="F").tolist()
            self.robot_mode = RobotMode[world.mode]
            self.time = Duration(world.time_ms)

    class Robot:
        def __init__(
            self,
            franka_address: str,
            realtime_config: RealtimeConfig = RealtimeConfig.kIgnore,
            log_size: int = 50,
        ) -> None:
            if world.connect_error is not None:
                raise RuntimeError(world.connect_error)
            if world.server_version != LIBRARY_SERVER_VERSION:
                raise IncompatibleVersionError(world.server_version, LIBRARY_SERVER_VERSION)
            self.franka_address = franka_address
            self.realtime_config = realtime_config

        def server_version(self) -> int:
            return world.server_version

        def read_once(self) -> RobotState:
            return RobotState()

        def automatic_error_recovery(self) -> None:
            world.recoveries += 1
            world.mode = "kIdle"

        def control_joint_position(
            self,
            motion_generator_callback,
            controller_mode: ControllerMode = ControllerMode.kJointImpedance,
            limit_rate: bool = True,
            cutoff_frequency: float = 100.0,
        ) -> None:
            world.control_calls.append(
                {
                    "controller_mode": controller_mode,
                    "limit_rate": limit_rate,
                    "cutoff_frequency": cutoff_frequency,
                }
            )
            world.mode = "kMove"
            cycle = 0
            while cycle < MAX_CYCLES:
                period_ms = 0 if cycle == 0 else world.late_cycles_ms.get(cycle, 1)
                world.time_ms += period_ms
                if cycle == world.reflex_at_cycle:
                    world.mode = "kReflex"
                    world.dq_rad_s = np.zeros(7)  # a reflex stops the arm
                    if world.reflex_once:
                        world.reflex_at_cycle = None
                    raise RuntimeError("libfranka: Motion aborted by reflex! ['joint_reflex']")
                if world.cycle_sleep_s:
                    time.sleep(world.cycle_sleep_s)
                if world.gil_held_wait_s:
                    _LIBC_KEEPING_THE_GIL.usleep(round(world.gil_held_wait_s * 1e6))
                command = motion_generator_callback(RobotState(), Duration(period_ms))
                if not isinstance(command, JointPositions):
                    raise TypeError("the motion generator must return JointPositions")
                q = np.array(command.q)
                if cycle == 0 and np.max(np.abs(q - world.q_desired_rad)) > START_TOLERANCE_RAD:
                    world.mode = "kReflex"
                    raise RuntimeError("libfranka: Motion aborted by reflex! ['joint_position_motion_generator_start_pose_invalid']")
                world.commands.append((command.q, command.motion_finished))
                world.dq_rad_s = (q - world.q_rad) / max(period_ms, 1) * 1000.0
                world.q_rad = q
                world.q_desired_rad = q.copy()
                cycle += 1
                if command.motion_finished:
                    world.mode = "kIdle"
                    world.dq_rad_s = np.zeros(7)
                    return
            raise RuntimeError("fake libfranka: the motion generator never finished")

    class GripperState:
        def __init__(self) -> None:
            self.width = world.gripper_width_m

    class Gripper:
        def __init__(self, franka_address: str) -> None:
            if world.gripper_server_version != LIBRARY_GRIPPER_SERVER_VERSION:
                raise IncompatibleVersionError(world.gripper_server_version, LIBRARY_GRIPPER_SERVER_VERSION)
            self.franka_address = franka_address

        def server_version(self) -> int:
            return world.gripper_server_version

        def read_once(self) -> GripperState:
            return GripperState()

        def homing(self) -> bool:
            world.gripper_calls.append(("homing",))
            world.gripper_width_m = 0.08
            return True

        def move(self, width: float, speed: float) -> bool:
            world.gripper_calls.append(("move", width, speed))
            world.gripper_width_m = width
            return True

        def grasp(
            self,
            width: float,
            speed: float,
            force: float,
            epsilon_inner: float = 0.005,
            epsilon_outer: float = 0.005,
        ) -> bool:
            """Close until the object stops the fingers; success within the tolerances."""
            world.gripper_calls.append(("grasp", width, speed, force, epsilon_inner, epsilon_outer))
            blocked = world.object_width_m is not None and world.object_width_m > width
            world.gripper_width_m = world.object_width_m if blocked else width
            return width - epsilon_inner <= world.gripper_width_m <= width + epsilon_outer

    libfranka = types.ModuleType("panda_py.libfranka")
    for value in (
        RealtimeConfig,
        ControllerMode,
        RobotMode,
        Duration,
        JointPositions,
        RobotState,
        Robot,
        GripperState,
        Gripper,
    ):
        setattr(libfranka, value.__name__, value)
    panda_py = types.ModuleType("panda_py")
    panda_py.__version__ = PANDA_PY_VERSION
    panda_py.IncompatibleVersionError = IncompatibleVersionError
    panda_py.libfranka = libfranka
    return panda_py, libfranka
