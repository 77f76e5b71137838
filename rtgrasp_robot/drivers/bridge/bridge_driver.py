"""The ``bridge`` driver: executes checked trajectories on a real (or franky-sim) arm through the bridge."""

from __future__ import annotations

import time
import uuid
from pathlib import Path

import numpy as np
from franka_bridge.facts import FRANKA_HAND
from franka_bridge.protocol import Command, MotionPhase, pack_array, unpack_array
from numpy.typing import NDArray

from rtgrasp_robot.drivers.bridge.client import BridgeClient, CurveKeys, StateSubscriber
from rtgrasp_robot.drivers.bridge.stillness import StillnessWindow
from rtgrasp_robot.drivers.driver import Driver, ExecutionRecord, GripperEvent, RecoveryResult
from rtgrasp_robot.errors import (
    BridgeError,
    DriverError,
    MotionStoppedError,
    TrajectoryRejectedError,
)
from rtgrasp_robot.planning.trajectory import JointTrajectory
from rtgrasp_robot.robot.model import RobotModel
from rtgrasp_robot.robot.served import check_served_urdf
from rtgrasp_robot.stops import pause

UPLOAD_TIMEOUT_S = 5.0
GRIPPER_MARGIN_S = 3.0
SETTLE_TOLERANCE_RAD = 0.01
REJECTION_CODES = frozenset({"REJECTED_LIMIT", "REJECTED_START", "REJECTED_SHAPE"})
RECOVER_TIMEOUT_S = 10.0
"""How long ``recover`` may take: libfranka's recovery and the bridge's relaxing motion [s]."""
WAIT_POLL_S = 0.005
"""How often a hold reads the robot's clock [s]."""
WAIT_SLOWDOWN = 10.0
"""How many times slower than real time a simulated robot's clock may run during a hold."""
FAULT_MODES = frozenset({"Reflex", "UserStopped"})
FINISHED_PHASES = frozenset({MotionPhase.DONE.value, MotionPhase.STOPPED.value, MotionPhase.FAILED.value})


def default_state_endpoint(endpoint: str) -> str:
    """The command endpoint's port + 1 on the same host, the bridge's default.

    Raises:
        ValueError: ``endpoint`` has no numeric port.
    """
    head, _, port = endpoint.rpartition(":")
    if not port.isdigit():
        raise ValueError(f"cannot derive the state endpoint from {endpoint!r}; set state_endpoint")
    return f"{head}:{int(port) + 1}"


class BridgeDriver(Driver):
    """A Franka arm behind the franka bridge.

    Args:
        endpoint: The bridge's command endpoint.
        state_endpoint: Its state stream (default: command port + 1).
        timeout_s: Per-attempt reply timeout [s].
        retries: Attempts per request (Lazy Pirate).
        heartbeat_period_s: Heartbeat period while a motion runs [s].
        server_public_key_file: The bridge's public key (CurveZMQ), or ``None``.
        client_secret_key_file: This client's secret key (CurveZMQ), or ``None``.
        max_width_m: The gripper's full opening [m].
        settle_timeout_s: How long :meth:`execute` waits for the measured q to reach the
            trajectory's start (the arm trails its last command a little) before uploading [s].
        robot: The planner's model; when the robot serves its URDF, :meth:`connect` checks that
            the two agree.
    """

    name = "bridge"
    simulated = False

    def __init__(
        self,
        endpoint: str,
        *,
        state_endpoint: str | None = None,
        timeout_s: float = 1.0,
        retries: int = 3,
        heartbeat_period_s: float = 0.05,
        server_public_key_file: str | Path | None = None,
        client_secret_key_file: str | Path | None = None,
        max_width_m: float = FRANKA_HAND.max_width_m,
        settle_timeout_s: float = 2.0,
        robot: RobotModel | None = None,
    ) -> None:
        super().__init__()
        self.robot = robot
        self.settle_timeout_s = settle_timeout_s
        if (server_public_key_file is None) != (client_secret_key_file is None):
            raise ValueError("CurveZMQ needs both the bridge's public key file and this client's secret key file")
        self.endpoint = endpoint
        self.state_endpoint = state_endpoint or default_state_endpoint(endpoint)
        self.timeout_s = timeout_s
        self.retries = retries
        self.heartbeat_period_s = heartbeat_period_s
        self.max_width_m = max_width_m
        self._key_files = (server_public_key_file, client_secret_key_file)
        self._client: BridgeClient | None = None
        self._state: StateSubscriber | None = None
        self._session = ""
        self._next_seq = 1
        self.description: dict = {}
        """The bridge's handshake reply: robot model, limits, versions."""
        self.last_record: ExecutionRecord | None = None
        """The measured q(t) of the last motion, also when it was stopped."""
        self.last_missed_cycles = 0
        """1 kHz cycles the bridge missed during the last motion."""
        self.served_model_error_m: float | None = None
        """How far the robot's served URDF puts the flange from the planner's model [m], if it serves one."""

    def connect(self) -> None:
        """Handshake with the bridge and subscribe to its state stream.

        Raises:
            BridgeConnectionError: The bridge does not answer.
            BridgeError: It speaks another protocol version.
            RobotModelMismatchError: The robot's served URDF disagrees with the planner's model.
        """
        keys = None
        server_public, client_secret = self._key_files
        if server_public is not None and client_secret is not None:
            keys = CurveKeys(Path(server_public), Path(client_secret))
        self._client = BridgeClient(self.endpoint, timeout_s=self.timeout_s, retries=self.retries, keys=keys)
        self._client.open()
        try:
            self.description = self._client.hello()
            if self.robot is not None and self.description.get("urdf"):
                self.served_model_error_m = check_served_urdf(self.robot, self.description["urdf"])
            self._session = uuid.uuid4().hex
            self._next_seq = 1
            self._state = StateSubscriber(self.state_endpoint, keys=keys)
        except BaseException:
            self._client.close()
            raise
        super().connect()

    def disconnect(self) -> None:
        """Close the sockets (the bridge keeps the arm holding)."""
        if self._client is not None:
            self._client.close()
        if self._state is not None:
            self._state.close()
        self._client = self._state = None
        super().disconnect()

    @property
    def client(self) -> BridgeClient:
        """The request/reply client (after :meth:`connect`)."""
        self._require_connected()
        if self._client is None:
            raise self.not_connected_error(f"{type(self).__name__} is not connected; call .connect() first")
        return self._client

    def _commander(self) -> BridgeClient:
        """The client, checked usable before a command reads any state: a lost bridge is then
        reported as the request that went unanswered, not as whichever read came first."""
        client = self.client
        client.ensure_usable()
        return client

    def state(self, timeout_s: float = 1.0) -> dict:
        """The latest message of the state stream (see ``drivers/franka_bridge/PROTOCOL.md``)."""
        self._require_connected()
        if self._state is None:
            raise self.not_connected_error(f"{type(self).__name__} is not connected; call .connect() first")
        return self._state.latest(timeout_s)

    @property
    def q_rad(self) -> NDArray[np.float64]:
        """The position the arm holds (7,) [rad]: libfranka's last command ``q_d``, which the next
        motion must continue; the measured q, a little off it, is ``state()["q_rad"]``."""
        return np.array(self.state()["q_desired_rad"])

    @property
    def q_measured_rad(self) -> NDArray[np.float64]:
        """The measured joint positions (7,) [rad]."""
        return np.array(self.state()["q_rad"])

    @property
    def robot_time_s(self) -> float:
        return float(self.state()["time_s"])

    @property
    def gripper_width_m(self) -> float:
        return float(self.state()["gripper_width_m"])

    def execute(self, trajectory: JointTrajectory) -> ExecutionRecord:
        """Upload the trajectory, heartbeat while the bridge runs it, and return what the arm did.

        Raises:
            TrajectoryRejectedError: The bridge's plan check refused it; nothing moved.
            MotionStoppedError: A stop (or the bridge's watchdog) braked it.
            BridgeConnectionError: The bridge stopped answering.
            DriverError: The robot failed the motion (e.g. a reflex).
        """
        client = self._commander()
        self._settle_at(trajectory.q_rad[0])
        seq = self._next_seq
        self._next_seq += 1
        args = {
            "session": self._session,
            "seq": seq,
            "name": trajectory.name,
            "dt_s": float(trajectory.dt_s),
            "q_rad": pack_array(trajectory.q_rad),
        }
        try:
            client.call(Command.EXECUTE, args, timeout_s=max(self.timeout_s, UPLOAD_TIMEOUT_S))
        except BridgeError as error:
            if error.code in REJECTION_CODES:
                raise TrajectoryRejectedError(f"the bridge refused '{trajectory.name}': {error.detail}") from None
            raise
        status = None
        while status is None or status["phase"] not in FINISHED_PHASES:
            pause(self.heartbeat_period_s)  # a stop request leaves here, and the trial loop brakes the arm
            status = client.call(Command.HEARTBEAT)["motion"]
            if status is None or (status["session"], status["seq"]) != (self._session, seq):
                raise DriverError(f"the bridge lost motion {seq} ('{trajectory.name}'); it reports {status}")
        result = client.call(Command.RESULT, {"seq": seq}, timeout_s=max(self.timeout_s, UPLOAD_TIMEOUT_S))
        phase = result["motion"]["phase"]
        if phase == MotionPhase.FAILED.value and not result["t_s"].get("shape", [0])[0]:
            raise DriverError(f"the robot failed '{trajectory.name}' before its first cycle: {result['motion']['reason']}")
        t = unpack_array(result["t_s"], columns=1, max_rows=10**7)[:, 0]
        q = unpack_array(result["q_rad"], columns=7, max_rows=10**7)
        record = ExecutionRecord(trajectory.name, t, q, completed=phase == MotionPhase.DONE.value)
        self.last_record = record
        self.last_missed_cycles = int(result["missed_cycles"])
        if phase == MotionPhase.STOPPED.value:
            raise MotionStoppedError(
                float(t[-1] - t[0]) if len(t) else 0.0, f"the bridge braked '{trajectory.name}' ({result['motion']['reason']})"
            )
        if phase == MotionPhase.FAILED.value:
            raise DriverError(f"the robot failed '{trajectory.name}': {result['motion']['reason']}")
        return record

    def _settle_at(self, q_start_rad: NDArray) -> None:
        """Wait until the measured q is within ``SETTLE_TOLERANCE_RAD`` of ``q_start_rad`` (the arm
        trails its last command), for at most ``settle_timeout_s``; the bridge's check decides after."""
        deadline = time.monotonic() + self.settle_timeout_s
        while np.abs(self.q_measured_rad - q_start_rad).max() > SETTLE_TOLERANCE_RAD and time.monotonic() < deadline:
            time.sleep(0.01)

    @property
    def fault(self) -> str | None:
        """The bridge's last robot error, or the robot's mode when it is in a reflex; ``None`` if neither."""
        state = self.state()
        if state["last_error"]:
            return state["last_error"]
        return f"the robot is in {state['robot_mode']} mode" if state["robot_mode"] in FAULT_MODES else None

    def settle(self, timeout_s: float = 2.0) -> NDArray[np.float64]:
        """Wait until the state messages show the arm still (:class:`StillnessWindow`: every joint's
        measured q within a small range over a span of robot time), for at most ``timeout_s`` [s];
        returns the measured q (7,) [rad]."""
        deadline = time.monotonic() + timeout_s
        window = StillnessWindow()
        state = self.state()
        while not window.add(float(state["time_s"]), np.array(state["q_rad"])) and time.monotonic() < deadline:
            state = self.state()  # each read waits for the stream's next message
        return np.array(state["q_rad"])

    def recover(self) -> RecoveryResult:
        """libfranka's automatic error recovery through the bridge, which then moves its hold onto
        the measured q when contact pushed the arm off it.

        Raises:
            BridgeError: The bridge does not allow recovery (``READ_ONLY``: started without
                ``--allow-recovery``), or the robot failed it.
        """
        data = self._commander().call(Command.RECOVER, timeout_s=max(self.timeout_s, RECOVER_TIMEOUT_S))
        return RecoveryResult(float(data["relaxed_rad"]), int(data["joint"]))

    def stop(self) -> ExecutionRecord | None:
        """Ask the bridge to brake a running motion to rest within the limits; returns ``None``."""
        self.client.call(Command.STOP, timeout_s=max(self.timeout_s, 2.0))
        return None

    def wait(self, duration_s: float) -> None:
        """Hold still for ``duration_s`` [s] of the robot's clock; the bridge holds the arm.

        The robot's clock is the wall clock on a real arm; a simulator's may run faster or slower.

        Raises:
            DriverError: The robot's clock did not advance by ``duration_s`` within
                :data:`WAIT_SLOWDOWN` times that much wall-clock time, plus a second.
            BridgeConnectionError: The state stream stopped.
        """
        self._require_connected()
        end_s = self.robot_time_s + duration_s
        deadline = time.monotonic() + WAIT_SLOWDOWN * duration_s + 1.0
        while (left_s := end_s - self.robot_time_s) > 0.0:
            if time.monotonic() > deadline:
                raise DriverError(
                    f"the robot's clock advanced {duration_s - left_s:.3f} s of a {duration_s:.3f} s hold in {WAIT_SLOWDOWN:g} times as long"
                )
            pause(min(left_s, WAIT_POLL_S))

    def _gripper(self, command: Command, args: dict, action: str, expected_s: float) -> GripperEvent:
        client = self._commander()
        start = self.robot_time_s
        data = client.call(command, args, timeout_s=expected_s + GRIPPER_MARGIN_S)
        return GripperEvent(action, start, self.robot_time_s, float(data["width_m"]), bool(data["success"]))

    def gripper_homing(self) -> GripperEvent:
        """Calibrate the fingers (they open fully)."""
        return self._gripper(Command.GRIPPER_HOMING, {}, "homing", 5.0)

    def _gripper_move(self, width_m: float, speed_m_s: float) -> GripperEvent:
        """Send the move to the bridge."""
        return self._gripper(Command.GRIPPER_MOVE, {"width_m": width_m, "speed_m_s": speed_m_s}, "move", self.max_width_m / speed_m_s)

    def _gripper_grasp(
        self, width_m: float, force_n: float, speed_m_s: float, epsilon_inner_m: float, epsilon_outer_m: float
    ) -> GripperEvent:
        """Send the grasp to the bridge (libfranka's grasp semantics)."""
        args = {
            "width_m": width_m,
            "speed_m_s": speed_m_s,
            "force_n": force_n,
            "epsilon_inner_m": epsilon_inner_m,
            "epsilon_outer_m": epsilon_outer_m,
        }
        return self._gripper(Command.GRIPPER_GRASP, args, "grasp", self.max_width_m / speed_m_s)


__all__ = ["BridgeDriver"]
