"""Each command's arguments and result, and the state message, as typed msgspec structs.

The bridge decodes a request's arguments into the struct :data:`ARGS_BY_COMMAND` names for its
command, so a missing field, a wrong type or a value out of range is refused (``BAD_ARGUMENT``)
before any handler runs; the ranges are the ``Meta`` constraints below. Results and the state
stream are encoded from the structs here, and travel as maps (``PROTOCOL.md``).
"""

from __future__ import annotations

from typing import Annotated, Any

import msgspec
from msgspec import Meta, Struct

from franka_bridge.facts import FRANKA_HAND
from franka_bridge.protocol import (
    MAX_ID_CHARS,
    MAX_NAME_CHARS,
    PROTOCOL_VERSION,
    Command,
    ErrorCode,
    MotionPhase,
    PackedArray,
    ProtocolError,
    Request,
)

GRIPPER_MAX_WIDTH_M = FRANKA_HAND.max_width_m
"""The Franka Hand's full opening [m] (from :mod:`franka_bridge.facts`)."""
GRIPPER_MAX_SPEED_M_S = FRANKA_HAND.max_speed_m_s
"""The fastest width speed the bridge passes on [m/s] (from :mod:`franka_bridge.facts`)."""
GRASP_MAX_FORCE_N = FRANKA_HAND.max_force_n
"""The largest grasp force the bridge passes on [N] (from :mod:`franka_bridge.facts`)."""

SessionId = Annotated[str, Meta(min_length=1, max_length=MAX_ID_CHARS)]
Sequence = Annotated[int, Meta(ge=1, le=2**63 - 1)]
Width = Annotated[float, Meta(ge=0.0, le=GRIPPER_MAX_WIDTH_M)]
"""Finger opening [m]; the bounds also refuse NaN."""
Speed = Annotated[float, Meta(gt=0.0, le=GRIPPER_MAX_SPEED_M_S)]
Force = Annotated[float, Meta(gt=0.0, le=GRASP_MAX_FORCE_N)]


# ------------------------------------------------------------------------------ arguments
class NoArgs(Struct, frozen=True):
    """A command without arguments (extra fields are ignored)."""


class HelloArgs(Struct, frozen=True):
    """``hello``: the client's protocol version and name."""

    protocol_version: int
    client: Annotated[str, Meta(max_length=MAX_NAME_CHARS)] = ""


class ExecuteArgs(Struct, frozen=True):
    """``execute``: one joint trajectory, sampled at the control period.

    Attributes:
        session: The client's random id; sequence numbers count per session.
        seq: From 1, increasing per session.
        name: What the motion is, for people.
        dt_s: Sample period [s]; the plan check accepts only the 1 kHz control period.
        q_rad: Positions (N, 7) [rad]; its shape is the plan check's (``REJECTED_SHAPE``).
    """

    session: SessionId
    seq: Sequence
    name: Annotated[str, Meta(max_length=MAX_NAME_CHARS)]
    dt_s: Annotated[float, Meta(gt=0.0, le=1.0)]
    q_rad: PackedArray


class ResultArgs(Struct, frozen=True):
    """``result``: which motion."""

    seq: Sequence


class GripperMoveArgs(Struct, frozen=True):
    """``gripper_move``: opening [m] and finger speed [m/s]."""

    width_m: Width
    speed_m_s: Speed


class GripperGraspArgs(Struct, frozen=True):
    """``gripper_grasp``: libfranka's grasp; success when the width ends within the tolerances."""

    width_m: Width
    speed_m_s: Speed
    force_n: Force
    epsilon_inner_m: Width
    epsilon_outer_m: Width


ARGS_BY_COMMAND: dict[Command, type[Struct]] = {
    Command.HELLO: HelloArgs,
    Command.HEARTBEAT: NoArgs,
    Command.STATE: NoArgs,
    Command.EXECUTE: ExecuteArgs,
    Command.RESULT: ResultArgs,
    Command.STOP: NoArgs,
    Command.RECOVER: NoArgs,
    Command.GRIPPER_HOMING: NoArgs,
    Command.GRIPPER_MOVE: GripperMoveArgs,
    Command.GRIPPER_GRASP: GripperGraspArgs,
}
"""The arguments each command takes."""

_ARGS_DECODERS = {command: msgspec.msgpack.Decoder(kind) for command, kind in ARGS_BY_COMMAND.items()}


def decode_args(request: Request) -> Struct:
    """The typed arguments of a request decoded by :func:`franka_bridge.protocol.decode_request`.

    Raises:
        ProtocolError: ``BAD_ARGUMENT``, naming the field and what it must be.
    """
    try:
        return _ARGS_DECODERS[request.command].decode(request.args)
    except msgspec.DecodeError as error:  # ValidationError is one
        raise ProtocolError(ErrorCode.BAD_ARGUMENT, f"{request.command.value}: {error}") from None


# ------------------------------------------------------------------------------ results
class MotionStatus(Struct, frozen=True):
    """Where a motion is (``motion`` in replies and the state stream).

    Attributes:
        progress: Fraction of the trajectory commanded so far (0..1).
        reason: Why it stopped or failed ("" otherwise).
    """

    session: str
    seq: int
    name: str
    phase: MotionPhase
    progress: float
    reason: str


class HelloReply(Struct, frozen=True):
    """``hello``: what the bridge serves (``PROTOCOL.md`` lists the fields)."""

    protocol_version: int
    robot_model: str
    limits: dict[str, list[float]]
    urdf: str | None
    urdf_note: str
    versions: dict[str, Any]
    read_only: bool
    watchdog_s: float
    start_tolerance_rad: float
    state_endpoint: str


class HeartbeatReply(Struct, frozen=True):
    """``heartbeat``: the last motion's status, or ``None``."""

    motion: MotionStatus | None


class ExecuteReply(Struct, frozen=True):
    """``execute``: whether the request repeated the running motion's, and its status."""

    duplicate: bool
    motion: MotionStatus


class ResultReply(Struct, frozen=True):
    """``result``: what the arm did during the last motion, one row per control cycle.

    Attributes:
        t_s: Robot clock (N, 1) [s].
        q_rad: Measured positions (N, 7) [rad].
        dq_rad_s: Measured velocities (N, 7) [rad/s].
        q_commanded_rad: Commanded positions (N, 7) [rad].
        missed_cycles: Control cycles the loop missed.
    """

    motion: MotionStatus
    t_s: PackedArray
    q_rad: PackedArray
    dq_rad_s: PackedArray
    q_commanded_rad: PackedArray
    missed_cycles: int


class StopReply(Struct, frozen=True):
    """``stop``: the motion's status and whether it was moving."""

    motion: MotionStatus | None
    was_moving: bool


class RecoverReply(Struct, frozen=True):
    """``recover``: how far the bridge moved its hold onto the measured state afterwards.

    Attributes:
        relaxed_rad: The largest joint distance between the last command and the measured q
            that the bridge's relaxing motion closed [rad]; 0 when the arm was where it was held.
        joint: The joint it was measured at, 1 to 7 (0 with ``relaxed_rad`` 0).
    """

    relaxed_rad: float
    joint: int


class GripperReply(Struct, frozen=True):
    """The gripper commands: libfranka's verdict, the settled width [m] and the duration [s]."""

    success: bool
    width_m: float
    duration_s: float


class State(Struct, frozen=True):
    """One message of the state stream, and the ``state`` command's result.

    Attributes:
        time_s: Robot clock of the sample [s].
        q_rad: Measured joint positions (7) [rad].
        dq_rad_s: Measured joint velocities (7) [rad/s].
        q_desired_rad: The last command, libfranka ``q_d`` (7) [rad].
        base_T_tcp: TCP pose in the base frame, 4x4 column-major (libfranka ``O_T_EE``), 16 floats.
        gripper_width_m: Finger width [m].
        robot_mode: libfranka robot mode, e.g. ``Idle``, ``Move``, ``Reflex``.
        motion: The motion status, or ``None``.
        last_error: The last robot or gripper error, "" if none.
        read_only: Whether the bridge refuses motions.
        pub_unix_s: Wall-clock time of publication [s since the epoch].
        v: The protocol version.
    """

    time_s: float
    q_rad: list[float]
    dq_rad_s: list[float]
    q_desired_rad: list[float]
    base_T_tcp: list[float]
    gripper_width_m: float
    robot_mode: str
    motion: MotionStatus | None
    last_error: str
    read_only: bool
    pub_unix_s: float
    v: int = PROTOCOL_VERSION


REPLY_BY_COMMAND: dict[Command, type[Struct]] = {
    Command.HELLO: HelloReply,
    Command.HEARTBEAT: HeartbeatReply,
    Command.STATE: State,
    Command.EXECUTE: ExecuteReply,
    Command.RESULT: ResultReply,
    Command.STOP: StopReply,
    Command.RECOVER: RecoverReply,
    Command.GRIPPER_HOMING: GripperReply,
    Command.GRIPPER_MOVE: GripperReply,
    Command.GRIPPER_GRASP: GripperReply,
}
"""The result each command's successful reply carries."""


def check_reply_data(command: Command, data: Any) -> None:
    """Check that a successful reply's ``data`` (a decoded map) is the result ``command`` returns.

    Raises:
        ProtocolError: ``MALFORMED``, naming the field and what it must be.
    """
    try:
        msgspec.convert(data, REPLY_BY_COMMAND[command])
    except msgspec.ValidationError as error:
        raise ProtocolError(ErrorCode.MALFORMED, f"its {command.value} result does not fit the protocol: {error}") from None


def check_state_data(data: Any) -> None:
    """Check that a decoded state message (a map) holds every field of :class:`State`.

    Raises:
        ProtocolError: ``MALFORMED``, naming the field and what it must be.
    """
    try:
        msgspec.convert(data, State)
    except msgspec.ValidationError as error:
        raise ProtocolError(ErrorCode.MALFORMED, f"a state message that does not fit the protocol: {error}") from None
