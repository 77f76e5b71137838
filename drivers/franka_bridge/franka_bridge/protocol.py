"""The bridge's wire schema, version 2, shared by the bridge and the application's client.

Every message is one ZeroMQ frame holding one msgpack map, encoded and decoded by msgspec. This
module holds the envelope (requests and replies, their codes and commands) and the codec; the
typed arguments and results of each command are in :mod:`franka_bridge.messages`. See
``PROTOCOL.md`` for the tables. It opens no sockets.
"""

from __future__ import annotations

import enum
import time
import uuid
from typing import Annotated, Any

import msgspec
import numpy as np
from msgspec import Meta, Struct, field
from numpy.typing import NDArray

PROTOCOL_VERSION = 2
DOF = 7
MAX_REQUEST_BYTES = 8 * 1024 * 1024
"""Largest request the bridge reads [bytes]: a 120 s trajectory at 1 kHz is 6.7 MB."""
MAX_TRAJECTORY_SAMPLES = 120_001
MAX_NAME_CHARS = 200
MAX_ID_CHARS = 64
MAX_STATE_BYTES = 1 << 20


class ErrorCode(str, enum.Enum):
    """Typed reasons a request failed; ``OK`` on success."""

    OK = "OK"
    MALFORMED = "MALFORMED"
    TOO_LARGE = "TOO_LARGE"
    VERSION_MISMATCH = "VERSION_MISMATCH"
    UNKNOWN_COMMAND = "UNKNOWN_COMMAND"
    BAD_ARGUMENT = "BAD_ARGUMENT"
    EXPIRED = "EXPIRED"
    READ_ONLY = "READ_ONLY"
    BUSY = "BUSY"
    REJECTED_LIMIT = "REJECTED_LIMIT"
    REJECTED_START = "REJECTED_START"
    REJECTED_SHAPE = "REJECTED_SHAPE"
    STALE_SEQUENCE = "STALE_SEQUENCE"
    NOT_FOUND = "NOT_FOUND"
    ROBOT_ERROR = "ROBOT_ERROR"
    GRIPPER_ERROR = "GRIPPER_ERROR"
    INTERNAL = "INTERNAL"


class Command(str, enum.Enum):
    """Request types. ``execute`` and the gripper commands move hardware."""

    HELLO = "hello"
    HEARTBEAT = "heartbeat"
    STATE = "state"
    EXECUTE = "execute"
    RESULT = "result"
    STOP = "stop"
    RECOVER = "recover"
    GRIPPER_HOMING = "gripper_homing"
    GRIPPER_MOVE = "gripper_move"
    GRIPPER_GRASP = "gripper_grasp"


MOVING_COMMANDS = frozenset({Command.EXECUTE, Command.RECOVER, Command.GRIPPER_HOMING, Command.GRIPPER_MOVE, Command.GRIPPER_GRASP})


class MotionPhase(str, enum.Enum):
    """Where a motion is: queued, running, braking (stop or watchdog), or finished."""

    IDLE = "idle"
    RUNNING = "running"
    BRAKING = "braking"
    DONE = "done"
    STOPPED = "stopped"
    FAILED = "failed"


class ProtocolError(Exception):
    """A message that does not follow this schema.

    Attributes:
        code: The :class:`ErrorCode` a reply carries.
    """

    def __init__(self, code: ErrorCode, message: str) -> None:
        super().__init__(message)
        self.code = code


class VersionMismatch(ProtocolError):
    """A message of another protocol version (``VERSION_MISMATCH``).

    Attributes:
        version: The version the message carried (``None`` when it had none; any value a peer sent).
    """

    def __init__(self, version: Any, message: str) -> None:
        super().__init__(ErrorCode.VERSION_MISMATCH, message)
        self.version = version


RequestId = Annotated[str, Meta(min_length=1, max_length=MAX_ID_CHARS)]
UnixTime = Annotated[float, Meta(ge=0.0, le=1e11)]
"""Wall-clock time [s since the epoch]; the bounds also refuse NaN and infinity."""


class Request(Struct, frozen=True):
    """One command to the bridge.

    Attributes:
        command: What to do.
        request_id: Unique per attempt family; a retry reuses it.
        deadline_unix_s: Wall-clock time after which the bridge must not start it [s since epoch].
        args: Command arguments: a map or a :mod:`franka_bridge.messages` struct when sent, the
            command's struct once the bridge decoded it, raw msgpack before (see ``PROTOCOL.md``).
        version: The protocol version it speaks.
    """

    command: Command = field(name="cmd")
    request_id: str = field(name="id")
    deadline_unix_s: float = field(name="deadline")
    args: Any = field(default_factory=dict)
    version: int = field(default=PROTOCOL_VERSION, name="v")


class Reply(Struct, frozen=True):
    """The bridge's answer to one :class:`Request`.

    Attributes:
        request_id: The request's id ("" when the request could not be parsed).
        code: ``ErrorCode.OK`` or why it failed.
        message: Human-readable detail ("" on success).
        data: Command results: a :mod:`franka_bridge.messages` struct when sent, a map when decoded.
        version: The protocol version it speaks.
    """

    request_id: str = field(name="id")
    code: ErrorCode
    message: str = ""
    data: Any = field(default_factory=dict)
    version: int = field(default=PROTOCOL_VERSION, name="v")

    @property
    def ok(self) -> bool:
        """Whether the command succeeded."""
        return self.code is ErrorCode.OK


class _Envelope(Struct, frozen=True):
    """A request as it arrives: the arguments stay raw until the command is known and due."""

    id: RequestId
    cmd: str
    deadline: UnixTime
    args: msgspec.Raw = msgspec.Raw(b"\x80")  # an empty map


class _Versioned(Struct):
    """Any message's version, read before anything else: a later version may change the rest."""

    v: Any = None


class PackedArray(Struct, frozen=True):
    """A float64 array on the wire: ``shape`` and the little-endian, C-order bytes ``f8``.

    Decoded, ``f8`` is a view into the received frame (no copy of a trajectory's megabytes).
    """

    shape: list[int]
    f8: memoryview


def new_request(command: Command, args: Any = None, *, timeout_s: float) -> Request:
    """A request with a fresh id whose deadline is ``timeout_s`` [s] from now.

    Args:
        command: What to do.
        args: Its arguments: a map or the command's :mod:`franka_bridge.messages` struct.
        timeout_s: How long the bridge may take to start it [s].
    """
    return Request(command, uuid.uuid4().hex, time.time() + timeout_s, {} if args is None else args)


def _encode_hook(obj: Any) -> Any:
    if isinstance(obj, np.generic):  # numpy scalars that reach an argument map
        return obj.item()
    raise TypeError(f"cannot encode {type(obj).__name__} on the bridge's wire")


_encoder = msgspec.msgpack.Encoder(enc_hook=_encode_hook)
_version_decoder = msgspec.msgpack.Decoder(_Versioned)
_envelope_decoder = msgspec.msgpack.Decoder(_Envelope)
_reply_decoder = msgspec.msgpack.Decoder(Reply)
_map_decoder = msgspec.msgpack.Decoder(dict[str, Any])


def encode(message: Any) -> bytes:
    """One frame holding ``message`` (a struct, or a map of plain values and structs)."""
    return _encoder.encode(message)


def _check_version(frame: bytes, max_bytes: int, what: str) -> None:
    if len(frame) > max_bytes:
        raise ProtocolError(ErrorCode.TOO_LARGE, f"message of {len(frame)} bytes exceeds the limit of {max_bytes} bytes")
    try:
        version = _version_decoder.decode(frame).v
    except msgspec.DecodeError as error:  # ValidationError too: a message must be a map
        raise ProtocolError(ErrorCode.MALFORMED, f"not a msgpack map: {error}") from None
    if isinstance(version, bool) or version != PROTOCOL_VERSION:
        raise VersionMismatch(version, what.format(version=version))


def encode_request(request: Request) -> bytes:
    """One frame for ``request``."""
    return encode(request)


def decode_request(frame: bytes, *, max_bytes: int = MAX_REQUEST_BYTES) -> Request:
    """Parse and validate the envelope of one request frame; its ``args`` stay raw msgpack.

    Raises:
        ProtocolError: Too large, not msgpack, wrong version, unknown command or bad envelope.
    """
    _check_version(
        frame,
        max_bytes,
        "protocol version {version!r} is not supported; this bridge speaks version "
        f"{PROTOCOL_VERSION}: install the same rtgrasp-robot release on the workstation and the robot PC",
    )
    try:
        envelope = _envelope_decoder.decode(frame)
    except msgspec.DecodeError as error:
        raise ProtocolError(ErrorCode.MALFORMED, f"bad request envelope: {error}") from None
    try:
        command = Command(envelope.cmd)
    except ValueError:
        raise ProtocolError(
            ErrorCode.UNKNOWN_COMMAND, f"unknown command {envelope.cmd!r}; choose one of {', '.join(c.value for c in Command)}"
        ) from None
    return Request(command, envelope.id, envelope.deadline, envelope.args)


def encode_reply(reply: Reply) -> bytes:
    """One frame for ``reply``."""
    return encode(reply)


def decode_reply(frame: bytes) -> Reply:
    """Parse one reply frame; its ``data`` is a map.

    Raises:
        ProtocolError: Not a reply of this protocol version.
    """
    _check_version(frame, MAX_REQUEST_BYTES * 2, f"bridge replied with protocol version {{version!r}}; expected {PROTOCOL_VERSION}")
    try:
        return _reply_decoder.decode(frame)
    except msgspec.DecodeError as error:
        raise ProtocolError(ErrorCode.MALFORMED, f"bad reply: {error}") from None


def encode_state(state: Any) -> bytes:
    """One frame of the state stream (a :class:`franka_bridge.messages.State`; ``PROTOCOL.md``, "State")."""
    return encode(state)


def decode_state(frame: bytes) -> dict[str, Any]:
    """Parse one state frame into a map.

    Raises:
        ProtocolError: Not a state message of this protocol version.
    """
    _check_version(frame, MAX_STATE_BYTES, f"state stream has protocol version {{version!r}}; expected {PROTOCOL_VERSION}")
    try:
        return _map_decoder.decode(frame)
    except msgspec.DecodeError as error:
        raise ProtocolError(ErrorCode.MALFORMED, f"bad state message: {error}") from None


def pack_array(values: NDArray) -> PackedArray:
    """A float64 array for the wire (little-endian, C order)."""
    array = np.ascontiguousarray(values, dtype="<f8")
    return PackedArray(list(array.shape), memoryview(array.tobytes()))


def unpack_array(obj: PackedArray | dict[str, Any], *, columns: int, max_rows: int) -> NDArray[np.float64]:
    """The (rows, columns) float64 array packed by :func:`pack_array` (or its decoded map).

    Raises:
        ProtocolError: Wrong layout, shape or size (``REJECTED_SHAPE``).
    """
    if not isinstance(obj, PackedArray):
        try:
            obj = msgspec.convert(obj, PackedArray)
        except msgspec.ValidationError as error:
            raise ProtocolError(
                ErrorCode.REJECTED_SHAPE, f"an array must be a map with 'shape' (list of ints) and 'f8' (bytes): {error}"
            ) from None
    shape = obj.shape
    if len(shape) != 2:
        raise ProtocolError(ErrorCode.REJECTED_SHAPE, f"expected a 2-d shape, got {shape!r}")
    rows, cols = shape
    if cols != columns or not 1 <= rows <= max_rows:
        raise ProtocolError(ErrorCode.REJECTED_SHAPE, f"shape {shape} is not (1..{max_rows}, {columns})")
    if len(obj.f8) != rows * cols * 8:
        raise ProtocolError(ErrorCode.REJECTED_SHAPE, f"{len(obj.f8)} bytes do not hold a {rows}x{cols} float64 array")
    return np.frombuffer(obj.f8, dtype="<f8").reshape(rows, cols).astype(np.float64)
