"""The bridge server: a REP command socket, a PUB state stream, and the 1 kHz control thread.

Threads, each owning what it touches:

- the *command* thread (the caller of :meth:`BridgeServer.serve`) owns the REP socket, decodes
  requests into typed structs (:mod:`franka_bridge.messages`), dispatches each to its handler from
  one table, and hands a checked motion to the control thread through a one-slot mailbox;
- the *control* thread owns the arm: between motions it reads the state at about 200 Hz, during a
  motion it runs the libfranka loop with :meth:`franka_bridge.control.MotionControl.step`, which
  does nothing but index the trajectory, record the measured ``q`` into a preallocated array, and
  check the stop flag and the heartbeat clock;
- the *gripper* thread owns the gripper: it runs one job at a time and polls the width between jobs;
- the *publisher* thread owns the PUB socket and serialises the latest state at ``state_rate_hz``.

The watchdog is a float comparison in the control loop: when the last request is older than
``watchdog_s`` during a motion (the client died or lost the network), the loop switches to a jerk-limited Ruckig brake computed from the
commanded state and holds at rest.
"""

from __future__ import annotations

import collections
import concurrent.futures
import logging
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import zmq
from msgspec import Struct
from numpy.typing import NDArray

from franka_bridge.backend import Backend, BackendError, Sample
from franka_bridge.checks import CheckFailed, Limits, check_trajectory, first_limit_violation
from franka_bridge.control import CONTROL_PERIOD_S, Heartbeat, Motion, MotionControl
from franka_bridge.messages import (
    ExecuteArgs,
    ExecuteReply,
    GripperGraspArgs,
    GripperMoveArgs,
    GripperReply,
    HeartbeatReply,
    HelloArgs,
    HelloReply,
    MotionStatus,
    RecoverReply,
    ResultArgs,
    ResultReply,
    State,
    StopReply,
    decode_args,
)
from franka_bridge.protocol import (
    DOF,
    MAX_REQUEST_BYTES,
    MAX_TRAJECTORY_SAMPLES,
    MOVING_COMMANDS,
    PROTOCOL_VERSION,
    Command,
    ErrorCode,
    MotionPhase,
    ProtocolError,
    Reply,
    Request,
    decode_request,
    encode_reply,
    encode_state,
    pack_array,
    unpack_array,
)

Handler = Callable[[Request, Any], Struct]
"""A command's handler: the request (for its deadline) and its typed arguments (the Struct its
command's schema decodes, so Any here), to its result."""

log = logging.getLogger("franka_bridge")

IDLE_READ_PERIOD_S = 0.005
GRIPPER_POLL_PERIOD_S = 0.05
SESSIONS_KEPT = 32
"""Clients whose last motion sequence number the bridge remembers."""
RELAX_LIMIT_FRACTION = 0.1
"""The share of the velocity, acceleration and jerk limits the relaxing motion of ``recover`` uses."""
RELAX_SESSION = "bridge-recover"
"""The session name of the bridge's own relaxing motions."""
RELAX_BEAT_PERIOD_S = 0.02


@dataclass(frozen=True, kw_only=True)
class BridgeConfig:
    """How the bridge serves.

    Attributes:
        command_endpoint: ZeroMQ endpoint of the REP command socket (loopback by default).
        state_endpoint: ZeroMQ endpoint of the PUB state stream.
        robot_model: ``"fr3"`` or ``"panda"``: selects the limits the plan check uses.
        limits: The limits themselves.
        read_only: Serve state only; every command that moves is refused with ``READ_ONLY``.
        allow_recovery: Whether ``recover`` (libfranka automatic error recovery) may run.
        watchdog_s: Longest silence from the client during a motion before braking [s].
        state_rate_hz: State stream rate [Hz].
        start_tolerance_rad: Accepted distance of a trajectory's start from the last commanded q [rad].
    """

    command_endpoint: str = "tcp://127.0.0.1:5555"
    state_endpoint: str = "tcp://127.0.0.1:5556"
    robot_model: str
    limits: Limits
    read_only: bool = False
    allow_recovery: bool = False
    watchdog_s: float = 0.25
    state_rate_hz: float = 200.0
    start_tolerance_rad: float = 1e-3


class BridgeServer:
    """Serves one robot over ZeroMQ. Build, then :meth:`start`, then :meth:`serve` (blocks).

    Args:
        config: Endpoints, limits and policies.
        backend: The robot SDK.
        context: ZeroMQ context (a new one by default).
        secure_socket: Called with each bound socket before ``bind`` (CurveZMQ setup).
    """

    def __init__(
        self,
        config: BridgeConfig,
        backend: Backend,
        *,
        context: zmq.Context | None = None,
        secure_socket: Callable[[zmq.Socket], None] | None = None,
    ) -> None:
        self.config = config
        self.backend = backend
        self.context = context or zmq.Context.instance()
        self._secure = secure_socket or (lambda socket: None)
        self._running = threading.Event()
        self._sample: Sample | None = None
        self._gripper_width_m = float("nan")
        self._last_error = ""
        self._heartbeat = Heartbeat()
        self._motion: Motion | None = None
        self._mailbox: queue.Queue[Motion] = queue.Queue(maxsize=1)
        self._gripper_jobs: queue.Queue[tuple[Callable[[], Any], concurrent.futures.Future]] = queue.Queue(maxsize=1)
        self._last_seq_by_session: collections.OrderedDict[str, int] = collections.OrderedDict()
        self._relax_count = 0
        self._threads: list[threading.Thread] = []
        self._command_socket: zmq.Socket | None = None
        self._state_socket: zmq.Socket | None = None
        self._command_endpoint = config.command_endpoint
        self._state_endpoint = config.state_endpoint
        self._handlers: dict[Command, Handler] = {
            Command.HELLO: self._on_hello,
            Command.HEARTBEAT: self._on_heartbeat,
            Command.STATE: self._on_state,
            Command.EXECUTE: self._on_execute,
            Command.RESULT: self._on_result,
            Command.STOP: self._on_stop,
            Command.RECOVER: self._on_recover,
            Command.GRIPPER_HOMING: self._on_gripper_homing,
            Command.GRIPPER_MOVE: self._on_gripper_move,
            Command.GRIPPER_GRASP: self._on_gripper_grasp,
        }
        """Every command's handler."""

    # ---------------------------------------------------------------- lifecycle

    def start(self) -> None:
        """Bind the sockets, connect to the robot and start the control, gripper and publisher threads.

        Raises:
            BackendError: An endpoint is taken, or the robot is unreachable or speaks an
                incompatible server version.
        """
        self._command_socket = self._bind(zmq.REP, self.config.command_endpoint)
        self._command_socket.setsockopt(zmq.MAXMSGSIZE, 2 * MAX_REQUEST_BYTES)
        self._command_endpoint = self._command_socket.getsockopt_string(zmq.LAST_ENDPOINT)
        self._state_socket = self._bind(zmq.PUB, self.config.state_endpoint)
        self._state_socket.setsockopt(zmq.SNDHWM, 2)
        self._state_endpoint = self._state_socket.getsockopt_string(zmq.LAST_ENDPOINT)
        self.backend.connect()
        self._sample = self.backend.read_once()
        self._gripper_width_m = self.backend.gripper_width_m()
        self._running.set()
        for target, name in ((self._control_loop, "control"), (self._gripper_loop, "gripper"), (self._publish_loop, "publisher")):
            thread = threading.Thread(target=target, name=f"bridge-{name}", daemon=True)
            thread.start()
            self._threads.append(thread)

    @property
    def endpoints(self) -> tuple[str, str]:
        """The command and state endpoints as bound (a ``*`` port resolved), after :meth:`start`."""
        return self._command_endpoint, self._state_endpoint

    def _bind(self, kind: int, endpoint: str) -> zmq.Socket:
        socket = self.context.socket(kind)
        socket.setsockopt(zmq.LINGER, 0)
        self._secure(socket)
        try:
            socket.bind(endpoint)
        except zmq.ZMQError as error:
            socket.close()
            raise BackendError(f"cannot bind {endpoint}: {error}") from None
        return socket

    def close(self) -> None:
        """Stop the threads (a running motion brakes first)."""
        motion = self._motion
        if motion is not None and not motion.finished.is_set():
            motion.stop_requested = True
            motion.finished.wait(5.0)
        self._running.clear()
        for thread in self._threads:
            thread.join(timeout=2.0)
        self.backend.close()

    # ---------------------------------------------------------------- control thread

    def _control_loop(self) -> None:
        while self._running.is_set():
            try:
                motion = self._mailbox.get(timeout=IDLE_READ_PERIOD_S)
            except queue.Empty:
                try:
                    self._sample = self.backend.read_once()
                except Exception as error:  # noqa: BLE001 - the SDK's exceptions have no common base
                    self._last_error = f"read failed: {error}"
                    time.sleep(0.1)
                continue
            self._run_motion(motion)

    def _run_motion(self, motion: Motion) -> None:
        control = MotionControl(motion, self.config.limits, self._heartbeat, watchdog_s=self.config.watchdog_s)

        def cycle(sample: Sample, period_s: float) -> tuple[NDArray[np.float64], bool]:
            self._sample = sample
            return control.step(sample, period_s)

        motion.phase = MotionPhase.RUNNING
        try:
            self.backend.run_joint_position_control(cycle)
            motion.phase = MotionPhase.STOPPED if control.braking else MotionPhase.DONE
        except Exception as error:  # noqa: BLE001 - a reflex or network error from the SDK ends the motion
            motion.phase = MotionPhase.FAILED
            motion.reason = f"{type(error).__name__}: {error}"
            self._last_error = motion.reason
            if self.config.allow_recovery:
                try:
                    self.backend.recover()
                except Exception as recovery_error:  # noqa: BLE001 - reported, not raised: the loop must go on
                    self._last_error += f"; automatic recovery failed: {recovery_error}"
        finally:
            motion.finished.set()

    # ---------------------------------------------------------------- gripper thread

    def _gripper_loop(self) -> None:
        next_poll = 0.0
        while self._running.is_set():
            try:
                job, future = self._gripper_jobs.get(timeout=GRIPPER_POLL_PERIOD_S)
            except queue.Empty:
                job = None
            if job is not None:
                try:
                    future.set_result(job())
                except Exception as error:  # noqa: BLE001 - handed to the waiting command thread
                    future.set_exception(error)
                next_poll = time.monotonic() + GRIPPER_POLL_PERIOD_S
            if time.monotonic() >= next_poll:
                try:
                    self._gripper_width_m = self.backend.gripper_width_m()
                except Exception as error:  # noqa: BLE001 - reported in the state stream
                    self._last_error = f"gripper read failed: {error}"
                next_poll = time.monotonic() + GRIPPER_POLL_PERIOD_S

    # ---------------------------------------------------------------- publisher thread

    def _latest_sample(self) -> Sample:
        """The latest robot state read.

        Raises:
            BackendError: :meth:`start` has not read the robot yet.
        """
        if self._sample is None:
            raise BackendError("the bridge has not read the robot yet: call start() first")
        return self._sample

    def state(self) -> State:
        """The latest state, as the state stream carries it."""
        sample = self._latest_sample()
        return State(
            time_s=sample.time_s,
            q_rad=sample.q_rad.tolist(),
            dq_rad_s=sample.dq_rad_s.tolist(),
            q_desired_rad=sample.q_desired_rad.tolist(),
            base_T_tcp=list(sample.base_T_tcp),
            gripper_width_m=self._gripper_width_m,
            robot_mode=sample.mode,
            motion=self._status(),
            last_error=self._last_error,
            read_only=self.config.read_only,
            pub_unix_s=time.time(),
        )

    def _publish_loop(self) -> None:
        socket = self._state_socket  # bound in start(); used by this thread only from here on
        if socket is None:
            raise BackendError("the state socket is not bound: call start() first")
        period = 1.0 / self.config.state_rate_hz
        next_time = time.monotonic()
        try:
            while self._running.is_set():
                try:
                    socket.send(encode_state(self.state()), zmq.NOBLOCK)
                except zmq.Again:
                    pass  # no subscriber keeps up; the next state supersedes this one
                next_time += period
                delay = next_time - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                else:
                    next_time = time.monotonic()
        finally:
            socket.close()

    # ---------------------------------------------------------------- command thread

    def serve(self, *, until: threading.Event | None = None) -> None:
        """Answer requests until ``until`` is set (forever by default); call after :meth:`start`."""
        socket = self._command_socket
        if socket is None:
            raise BackendError("the command socket is not bound: call start() first")
        poller = zmq.Poller()
        poller.register(socket, zmq.POLLIN)
        try:
            while until is None or not until.is_set():
                if not poller.poll(50):
                    continue
                frames = socket.recv_multipart()
                reply = self.handle(frames)
                socket.send(encode_reply(reply))
        finally:
            socket.close()

    def handle(self, frames: list[bytes]) -> Reply:
        """Answer one request; never raises."""
        try:
            if len(frames) != 1:
                raise ProtocolError(ErrorCode.MALFORMED, f"a request is one frame, got {len(frames)}")
            request = decode_request(frames[0])
        except ProtocolError as error:
            log.warning("refused a message: %s", error)
            return Reply("", error.code, str(error))
        self._heartbeat.beat()
        try:
            if time.time() > request.deadline_unix_s:
                raise ProtocolError(ErrorCode.EXPIRED, f"request {request.command.value} arrived after its deadline; not run")
            if self.config.read_only and request.command in MOVING_COMMANDS:
                raise ProtocolError(ErrorCode.READ_ONLY, f"the bridge serves state only (read-only mode); {request.command.value} refused")
            data = self._handlers[request.command](request, decode_args(request))
            return Reply(request.request_id, ErrorCode.OK, "", data)
        except (ProtocolError, CheckFailed) as error:
            return Reply(request.request_id, error.code, str(error))
        except BackendError as error:
            return Reply(request.request_id, ErrorCode.ROBOT_ERROR, str(error))
        except Exception as error:  # one bad request must not take the bridge down
            log.exception("internal error on %s", request.command.value)
            return Reply(request.request_id, ErrorCode.INTERNAL, f"{type(error).__name__}: {error}")

    def _busy(self) -> bool:
        return self._motion is not None and not self._motion.finished.is_set()

    def _status(self) -> MotionStatus | None:
        motion = self._motion
        return motion.status() if motion is not None else None

    def _on_hello(self, request: Request, args: HelloArgs) -> HelloReply:
        if args.protocol_version != PROTOCOL_VERSION:
            raise ProtocolError(
                ErrorCode.VERSION_MISMATCH, f"client speaks protocol {args.protocol_version}, the bridge speaks {PROTOCOL_VERSION}"
            )
        return HelloReply(
            protocol_version=PROTOCOL_VERSION,
            robot_model=self.config.robot_model,
            limits=self.config.limits.as_dict(),
            urdf=self.backend.urdf,
            urdf_note=self.backend.urdf_note,
            versions=self.backend.versions,
            read_only=self.config.read_only,
            watchdog_s=self.config.watchdog_s,
            start_tolerance_rad=self.config.start_tolerance_rad,
            state_endpoint=self._state_endpoint,
        )

    def _on_heartbeat(self, request: Request, args: Struct) -> HeartbeatReply:
        return HeartbeatReply(self._status())

    def _on_state(self, request: Request, args: Struct) -> State:
        return self.state()

    def _on_execute(self, request: Request, args: ExecuteArgs) -> ExecuteReply:
        motion = self._motion
        if motion is not None and (args.session, args.seq) == (motion.session, motion.seq):
            return ExecuteReply(duplicate=True, motion=motion.status())
        last_seq = self._last_seq_by_session.get(args.session, 0)
        if args.seq <= last_seq:
            raise ProtocolError(
                ErrorCode.STALE_SEQUENCE, f"sequence number {args.seq} of session {args.session} is not after its last one, {last_seq}"
            )
        if motion is not None and not motion.finished.is_set():
            raise ProtocolError(ErrorCode.BUSY, f"motion {motion.seq} ('{motion.name}') is still running")
        try:
            q_rad = unpack_array(args.q_rad, columns=DOF, max_rows=MAX_TRAJECTORY_SAMPLES)
        except ProtocolError as error:
            raise CheckFailed(error.code, str(error)) from None
        sample = self._latest_sample()
        check_trajectory(
            q_rad,
            args.dt_s,
            self.config.limits,
            sample.q_rad,
            q_desired_rad=sample.q_desired_rad,
            start_tolerance_rad=self.config.start_tolerance_rad,
        )
        motion = Motion(args.session, args.seq, args.name, q_rad)
        self._last_seq_by_session[args.session] = args.seq
        self._last_seq_by_session.move_to_end(args.session)
        while len(self._last_seq_by_session) > SESSIONS_KEPT:
            self._last_seq_by_session.popitem(last=False)
        self._motion = motion
        self._mailbox.put_nowait(motion)
        return ExecuteReply(duplicate=False, motion=motion.status())

    def _on_result(self, request: Request, args: ResultArgs) -> ResultReply:
        motion = self._motion
        if motion is None or motion.seq != args.seq:
            raise ProtocolError(ErrorCode.NOT_FOUND, f"no record of motion {args.seq}; the bridge keeps the last motion only")
        if not motion.finished.is_set():
            raise ProtocolError(ErrorCode.BUSY, f"motion {args.seq} is still {motion.phase.value}")
        n = motion.cycles
        return ResultReply(
            motion=motion.status(),
            t_s=pack_array(motion.t_s[:n, None]),
            q_rad=pack_array(motion.q_measured_rad[:n]),
            dq_rad_s=pack_array(motion.dq_measured_rad_s[:n]),
            q_commanded_rad=pack_array(motion.q_commanded_rad[:n]),
            missed_cycles=motion.missed_cycles,
        )

    def _on_stop(self, request: Request, args: Struct) -> StopReply:
        motion = self._motion
        if motion is None or motion.finished.is_set():
            return StopReply(self._status(), was_moving=False)
        motion.stop_requested = True
        motion.finished.wait(max(0.0, request.deadline_unix_s - time.time()))
        return StopReply(motion.status(), was_moving=True)

    def _on_recover(self, request: Request, args: Struct) -> RecoverReply:
        """libfranka's automatic error recovery, then :meth:`_relax_onto_measured`."""
        if not self.config.allow_recovery:
            raise ProtocolError(ErrorCode.READ_ONLY, "automatic error recovery is disabled in this bridge's config (--allow-recovery)")
        if self._busy():
            raise ProtocolError(ErrorCode.BUSY, "a motion is running")
        self.backend.recover()
        self._last_error = ""
        return self._relax_onto_measured(request)

    def _relax_onto_measured(self, request: Request) -> RecoverReply:
        """Move the held command onto the measured q when contact has pushed the arm off it.

        A pushed arm holds a command it cannot reach, and every trajectory must start at that
        command and near the measured q: none can. This motion starts at the command (libfranka's
        start condition) and ends at rest at the measured q, within a tenth of the limits, so the
        contact force eases and the arm stays where it is; the next trajectory is then planned from
        there. The command thread beats the watchdog while it runs, up to the request's deadline.

        Raises:
            CheckFailed: The relaxing motion breaks a limit (``REJECTED_LIMIT``).
            BackendError: The robot failed it.
        """
        from franka_bridge.profiles import rest_to_rest

        sample = self._latest_sample()
        q_held = np.asarray(sample.q_desired_rad, dtype=float)
        q_measured = np.asarray(sample.q_rad, dtype=float)
        offset = np.abs(q_measured - q_held)
        joint = int(np.argmax(offset))
        if offset[joint] <= self.config.start_tolerance_rad:
            return RecoverReply(relaxed_rad=0.0, joint=0)
        limits, share = self.config.limits, RELAX_LIMIT_FRACTION
        profile = rest_to_rest(
            q_held,
            q_measured,
            np.asarray(limits.dq_max_rad_s) * share,
            np.asarray(limits.ddq_max_rad_s2) * share,
            np.asarray(limits.dddq_max_rad_s3) * share,
            CONTROL_PERIOD_S,
        )
        cycles = int(round(profile.duration / CONTROL_PERIOD_S))
        q_rad = np.array([profile.at_time(k * CONTROL_PERIOD_S)[0] for k in range(cycles + 1)])
        q_rad[0], q_rad[-1] = q_held, q_measured
        violation = first_limit_violation(q_rad, CONTROL_PERIOD_S, limits)
        if violation is not None:
            raise CheckFailed(ErrorCode.REJECTED_LIMIT, f"the relaxing motion of recover: {violation.message()}")
        self._relax_count += 1
        motion = Motion(RELAX_SESSION, self._relax_count, "relax onto the measured state", q_rad)
        self._motion = motion
        self._mailbox.put_nowait(motion)
        while not motion.finished.wait(RELAX_BEAT_PERIOD_S):
            self._heartbeat.beat()
            if time.time() > request.deadline_unix_s:
                motion.stop_requested = True
        if motion.phase is MotionPhase.FAILED:
            raise BackendError(f"the relaxing motion of recover failed: {motion.reason}")
        log.info("recover: relaxed the hold by %.4g rad at joint %d onto the measured state", offset[joint], joint + 1)
        return RecoverReply(relaxed_rad=float(offset[joint]), joint=joint + 1)

    def _gripper(self, request: Request, job: Callable[[], tuple[bool, float]]) -> GripperReply:
        if self._busy():
            raise ProtocolError(ErrorCode.BUSY, "the arm is moving; gripper commands wait until it is at rest")
        future: concurrent.futures.Future = concurrent.futures.Future()
        try:
            self._gripper_jobs.put_nowait((job, future))
        except queue.Full:
            raise ProtocolError(ErrorCode.BUSY, "a gripper command is already running") from None
        start = time.monotonic()
        try:
            success, width_m = future.result(timeout=max(0.0, request.deadline_unix_s - time.time()))
        except concurrent.futures.TimeoutError:
            raise ProtocolError(ErrorCode.EXPIRED, f"{request.command.value} did not finish before its deadline") from None
        except Exception as error:  # noqa: BLE001 - the SDK's gripper exceptions
            raise ProtocolError(ErrorCode.GRIPPER_ERROR, f"{request.command.value} failed: {error}") from None
        self._gripper_width_m = width_m
        return GripperReply(success=bool(success), width_m=width_m, duration_s=time.monotonic() - start)

    def _on_gripper_homing(self, request: Request, args: Struct) -> GripperReply:
        return self._gripper(request, self.backend.gripper_homing)

    def _on_gripper_move(self, request: Request, args: GripperMoveArgs) -> GripperReply:
        return self._gripper(request, lambda: self.backend.gripper_move(args.width_m, args.speed_m_s))

    def _on_gripper_grasp(self, request: Request, args: GripperGraspArgs) -> GripperReply:
        return self._gripper(
            request,
            lambda: self.backend.gripper_grasp(args.width_m, args.speed_m_s, args.force_n, args.epsilon_inner_m, args.epsilon_outer_m),
        )
