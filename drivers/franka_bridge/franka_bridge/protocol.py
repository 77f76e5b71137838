"""The bridge's wire schema, version 1, shared by the bridge and the application's client.

Every message is one ZeroMQ frame holding one msgpack map. See ``PROTOCOL.md`` for the tables.
This module only encodes, decodes and validates; it opens no sockets.
"""

from __future__ import annotations

import enum
import math
import time
import uuid
from dataclasses import dataclass, field
from typing import Any

import msgpack
import numpy as np
from numpy.typing import NDArray

PROTOCOL_VERSION = 1
DOF = 7
MAX_REQUEST_BYTES = 8 * 1024 * 1024
"""Largest request the bridge reads [bytes]: a 120 s trajectory at 1 kHz is 6.7 MB."""
MAX_TRAJECTORY_SAMPLES = 120_001
MAX_NAME_CHARS = 200
MAX_ID_CHARS = 64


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


@dataclass(frozen=True)
class Request:
    """One command to the bridge.

    Attributes:
        command: What to do.
        request_id: Unique per attempt family; a retry reuses it.
        deadline_unix_s: Wall-clock time after which the bridge must not start it [s since epoch].
        args: Command arguments (see ``PROTOCOL.md``).
    """

    command: Command
    request_id: str
    deadline_unix_s: float
    args: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Reply:
    """The bridge's answer to one :class:`Request`.

    Attributes:
        request_id: The request's id ("" when the request could not be parsed).
        code: ``ErrorCode.OK`` or why it failed.
        message: Human-readable detail ("" on success).
        data: Command results.
    """

    request_id: str
    code: ErrorCode
    message: str = ""
    data: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """Whether the command succeeded."""
        return self.code is ErrorCode.OK


def new_request(command: Command, args: dict[str, Any] | None = None, *, timeout_s: float) -> Request:
    """A request with a fresh id whose deadline is ``timeout_s`` [s] from now."""
    return Request(command, uuid.uuid4().hex, time.time() + timeout_s, dict(args or {}))


def _pack(obj: dict[str, Any]) -> bytes:
    return msgpack.packb(obj, use_bin_type=True)


def encode_request(request: Request) -> bytes:
    """One frame for ``request``."""
    return _pack(
        {"v": PROTOCOL_VERSION, "id": request.request_id, "cmd": request.command.value, "deadline": request.deadline_unix_s, "args": request.args}
    )


def _unpack(frame: bytes, max_bytes: int) -> dict[str, Any]:
    if len(frame) > max_bytes:
        raise ProtocolError(ErrorCode.TOO_LARGE, f"message of {len(frame)} bytes exceeds the limit of {max_bytes} bytes")
    try:
        obj = msgpack.unpackb(frame, raw=False, strict_map_key=True, max_bin_len=max_bytes, max_str_len=1 << 16)
    except Exception as error:  # msgpack raises several unrelated types for bad input
        raise ProtocolError(ErrorCode.MALFORMED, f"not a msgpack message: {type(error).__name__}: {error}") from None
    if not isinstance(obj, dict):
        raise ProtocolError(ErrorCode.MALFORMED, f"a message must be a map, got {type(obj).__name__}")
    return obj


def decode_request(frame: bytes, *, max_bytes: int = MAX_REQUEST_BYTES) -> Request:
    """Parse and validate the envelope of one request frame.

    Raises:
        ProtocolError: Too large, not msgpack, wrong version, unknown command or bad envelope.
    """
    obj = _unpack(frame, max_bytes)
    version = obj.get("v")
    if version != PROTOCOL_VERSION:
        raise ProtocolError(
            ErrorCode.VERSION_MISMATCH,
            f"protocol version {version!r} is not supported; this bridge speaks version {PROTOCOL_VERSION}: "
            "install the same rtgrasp-robot release on the workstation and the robot PC",
        )
    request_id = obj.get("id")
    if not isinstance(request_id, str) or not 0 < len(request_id) <= MAX_ID_CHARS:
        raise ProtocolError(ErrorCode.MALFORMED, f"'id' must be a string of 1..{MAX_ID_CHARS} characters")
    deadline = obj.get("deadline")
    if isinstance(deadline, bool) or not isinstance(deadline, (int, float)) or not math.isfinite(deadline):
        raise ProtocolError(ErrorCode.MALFORMED, "'deadline' must be a finite number [s since epoch]")
    try:
        command = Command(obj.get("cmd"))
    except ValueError:
        raise ProtocolError(
            ErrorCode.UNKNOWN_COMMAND, f"unknown command {obj.get('cmd')!r}; choose one of {', '.join(c.value for c in Command)}"
        ) from None
    args = obj.get("args", {})
    if not isinstance(args, dict):
        raise ProtocolError(ErrorCode.MALFORMED, "'args' must be a map")
    return Request(command, request_id, float(deadline), args)


def encode_reply(reply: Reply) -> bytes:
    """One frame for ``reply``."""
    return _pack({"v": PROTOCOL_VERSION, "id": reply.request_id, "code": reply.code.value, "message": reply.message, "data": reply.data})


def decode_reply(frame: bytes) -> Reply:
    """Parse one reply frame.

    Raises:
        ProtocolError: Not a reply of this protocol version.
    """
    obj = _unpack(frame, MAX_REQUEST_BYTES * 2)
    if obj.get("v") != PROTOCOL_VERSION:
        raise ProtocolError(ErrorCode.VERSION_MISMATCH, f"bridge replied with protocol version {obj.get('v')!r}; expected {PROTOCOL_VERSION}")
    try:
        code = ErrorCode(obj.get("code"))
    except ValueError:
        raise ProtocolError(ErrorCode.MALFORMED, f"unknown error code {obj.get('code')!r}") from None
    return Reply(str(obj.get("id", "")), code, str(obj.get("message", "")), dict(obj.get("data") or {}))


def encode_state(state: dict[str, Any]) -> bytes:
    """One frame of the state stream (see ``PROTOCOL.md``, "State")."""
    return _pack({"v": PROTOCOL_VERSION, **state})


def decode_state(frame: bytes) -> dict[str, Any]:
    """Parse one state frame.

    Raises:
        ProtocolError: Not a state message of this protocol version.
    """
    obj = _unpack(frame, 1 << 20)
    if obj.get("v") != PROTOCOL_VERSION:
        raise ProtocolError(ErrorCode.VERSION_MISMATCH, f"state stream has protocol version {obj.get('v')!r}; expected {PROTOCOL_VERSION}")
    return obj


def pack_array(values: NDArray) -> dict[str, Any]:
    """A float64 array as ``{"shape": [...], "f8": bytes}`` (little-endian, C order)."""
    array = np.ascontiguousarray(values, dtype="<f8")
    return {"shape": list(array.shape), "f8": array.tobytes()}


def unpack_array(obj: Any, *, columns: int, max_rows: int) -> NDArray[np.float64]:
    """The (rows, columns) float64 array packed by :func:`pack_array`.

    Raises:
        ProtocolError: Wrong layout, shape or size (``REJECTED_SHAPE``).
    """
    if not isinstance(obj, dict) or not isinstance(obj.get("f8"), bytes) or not isinstance(obj.get("shape"), list):
        raise ProtocolError(ErrorCode.REJECTED_SHAPE, "an array must be a map with 'shape' (list) and 'f8' (bytes)")
    shape = obj["shape"]
    if len(shape) != 2 or not all(isinstance(n, int) and not isinstance(n, bool) for n in shape):
        raise ProtocolError(ErrorCode.REJECTED_SHAPE, f"expected a 2-d shape, got {shape!r}")
    rows, cols = shape
    if cols != columns or not 1 <= rows <= max_rows:
        raise ProtocolError(ErrorCode.REJECTED_SHAPE, f"shape {shape} is not (1..{max_rows}, {columns})")
    if len(obj["f8"]) != rows * cols * 8:
        raise ProtocolError(ErrorCode.REJECTED_SHAPE, f"{len(obj['f8'])} bytes do not hold a {rows}x{cols} float64 array")
    return np.frombuffer(obj["f8"], dtype="<f8").reshape(rows, cols).astype(np.float64)
