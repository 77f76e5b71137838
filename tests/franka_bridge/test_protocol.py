"""The wire codec: requests, replies and arrays round-trip, and bad frames raise typed errors."""

from __future__ import annotations

import msgspec
import numpy as np
import pytest
from franka_bridge.protocol import (
    PROTOCOL_VERSION,
    Command,
    ErrorCode,
    PackedArray,
    ProtocolError,
    Reply,
    decode_reply,
    decode_request,
    decode_state,
    encode,
    encode_reply,
    encode_request,
    new_request,
    pack_array,
    unpack_array,
)


def envelope(**fields) -> bytes:
    return msgspec.msgpack.encode({"v": PROTOCOL_VERSION, "id": "a", "cmd": "hello", "deadline": 1e9, "args": {}, **fields})


def test_requests_replies_and_arrays_round_trip():
    q = np.random.default_rng(0).normal(size=(1234, 7))
    request = new_request(Command.EXECUTE, {"seq": np.int64(3), "q_rad": pack_array(q)}, timeout_s=2.0)
    decoded = decode_request(encode_request(request))
    assert decoded.command is Command.EXECUTE and decoded.request_id == request.request_id
    assert decoded.deadline_unix_s == request.deadline_unix_s
    args = msgspec.msgpack.decode(decoded.args)  # the arguments stay raw until their command's struct decodes them
    assert args["seq"] == 3
    np.testing.assert_array_equal(unpack_array(args["q_rad"], columns=7, max_rows=2000), q)
    reply = decode_reply(encode_reply(Reply("abc", ErrorCode.BUSY, "still moving", {"x": 1})))
    assert reply.code is ErrorCode.BUSY and not reply.ok and reply.data == {"x": 1} and reply.request_id == "abc"


def test_the_wire_names_are_the_schemas():
    frame = msgspec.msgpack.decode(encode_request(new_request(Command.STOP, timeout_s=1.0)))
    assert set(frame) == {"v", "id", "cmd", "deadline", "args"} and frame["v"] == PROTOCOL_VERSION and frame["cmd"] == "stop"
    assert set(msgspec.msgpack.decode(encode_reply(Reply("a", ErrorCode.OK)))) == {"v", "id", "code", "message", "data"}


@pytest.mark.parametrize(
    "frame, code",
    [
        (b"\xc1", ErrorCode.MALFORMED),
        (b"\x93\x01\x02\x03", ErrorCode.MALFORMED),
        (msgspec.msgpack.encode({"v": PROTOCOL_VERSION + 1}), ErrorCode.VERSION_MISMATCH),
        (msgspec.msgpack.encode({"v": True}), ErrorCode.VERSION_MISMATCH),
        (b"x" * 100, ErrorCode.TOO_LARGE),
        (envelope(id=""), ErrorCode.MALFORMED),
        (envelope(id=7), ErrorCode.MALFORMED),
        (envelope(deadline=float("nan")), ErrorCode.MALFORMED),
        (envelope(deadline="soon"), ErrorCode.MALFORMED),
        (envelope(cmd="launch"), ErrorCode.UNKNOWN_COMMAND),
    ],
)
def test_bad_frames_raise_typed_errors(frame, code):
    with pytest.raises(ProtocolError) as caught:
        decode_request(frame, max_bytes=64)
    assert caught.value.code is code


def test_another_version_is_named_in_replies_and_states():
    other = msgspec.msgpack.encode({"v": 1, "id": "a", "code": "OK"})
    with pytest.raises(ProtocolError, match="protocol version 1; expected 2") as caught:
        decode_reply(other)
    assert caught.value.code is ErrorCode.VERSION_MISMATCH
    assert caught.value.version == 1, "the client names the bridge's version"
    with pytest.raises(ProtocolError, match="state stream has protocol version 1"):
        decode_state(msgspec.msgpack.encode({"v": 1}))
    with pytest.raises(ProtocolError, match="bad reply") as caught:
        decode_reply(msgspec.msgpack.encode({"v": PROTOCOL_VERSION, "id": "a", "code": "FINE"}))
    assert caught.value.code is ErrorCode.MALFORMED


def test_arrays_of_the_wrong_shape_are_refused():
    with pytest.raises(ProtocolError, match="shape"):
        unpack_array(pack_array(np.zeros((5, 6))), columns=7, max_rows=10)
    packed = pack_array(np.zeros((5, 7)))
    with pytest.raises(ProtocolError, match="bytes"):
        unpack_array(PackedArray(packed.shape, packed.f8[:-8]), columns=7, max_rows=10)
    with pytest.raises(ProtocolError, match="2-d") as caught:
        unpack_array({"shape": [5], "f8": b""}, columns=7, max_rows=10)
    assert caught.value.code is ErrorCode.REJECTED_SHAPE
    with pytest.raises(ProtocolError, match="'f8'"):
        unpack_array({"shape": [1, 7]}, columns=7, max_rows=10)


def test_what_the_wire_cannot_carry_is_named():
    with pytest.raises(TypeError, match="cannot encode object"):
        encode({"x": object()})


def test_a_result_or_state_that_does_not_fit_its_struct_is_malformed():
    from franka_bridge.messages import check_reply_data, check_state_data
    from franka_bridge.protocol import Command

    check_reply_data(Command.STOP, {"motion": None, "was_moving": False})
    with pytest.raises(
        ProtocolError, match=r"its stop result does not fit the protocol: Object missing required field `was_moving`"
    ) as caught:
        check_reply_data(Command.STOP, {"motion": None})
    assert caught.value.code is ErrorCode.MALFORMED
    with pytest.raises(ProtocolError, match="its heartbeat result does not fit the protocol"):
        check_reply_data(Command.HEARTBEAT, {"motion": {"phase": "flying"}})
    with pytest.raises(ProtocolError, match="a state message that does not fit the protocol"):
        check_state_data({"v": PROTOCOL_VERSION, "q_rad": "seven"})
