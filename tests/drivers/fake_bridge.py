"""Stand-ins for a franka bridge on real loopback ZeroMQ sockets: one that answers as told, and
the faulty answers a broken or outdated bridge gives (no simulator needed)."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import msgspec
import zmq
from franka_bridge.checks import LIMITS_BY_MODEL
from franka_bridge.messages import HelloReply
from franka_bridge.protocol import PROTOCOL_VERSION, ErrorCode, Reply, Request, decode_request, encode, encode_reply

Answer = Callable[[bytes], bytes | None]
"""A request frame to the reply frame, or ``None`` to fall silent for good."""


@contextmanager
def answering_frames(answer: Answer, bind: str = "tcp://127.0.0.1:*") -> Iterator[tuple[str, zmq.Context]]:
    """A REP socket bound to ``bind`` that replies ``answer(frame)`` to each request frame, and
    goes silent for good at the first ``None``; yields its endpoint and its ZeroMQ context."""
    context = zmq.Context()
    rep = context.socket(zmq.REP)
    rep.setsockopt(zmq.LINGER, 0)
    rep.setsockopt(zmq.RCVTIMEO, 50)  # not Socket.poll, which a test replaces for the client
    rep.bind(bind)
    stop = threading.Event()

    def serve() -> None:
        while not stop.is_set():
            try:
                frame = rep.recv()
            except zmq.Again:
                continue
            reply = answer(frame)
            if reply is None:
                return
            rep.send(reply)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield rep.getsockopt_string(zmq.LAST_ENDPOINT), context
    finally:
        stop.set()
        thread.join(timeout=2)
        rep.close()
        context.term()


@contextmanager
def answering(answer: Callable[[Request], Reply | None], bind: str = "tcp://127.0.0.1:*") -> Iterator[tuple[str, zmq.Context]]:
    """:func:`answering_frames` for an ``answer`` that takes decoded requests and returns replies."""

    def frames(frame: bytes) -> bytes | None:
        reply = answer(decode_request(frame))
        return None if reply is None else encode_reply(reply)

    with answering_frames(frames, bind) as served:
        yield served


def hello_data(version: int = PROTOCOL_VERSION) -> dict:
    """A ``hello`` result as a bridge serving an FR3 without a URDF gives it."""
    reply = HelloReply(
        protocol_version=version,
        robot_model="fr3",
        limits=LIMITS_BY_MODEL["fr3"].as_dict(),
        urdf=None,
        urdf_note="a stand-in",
        versions={"sdk": "none"},
        read_only=False,
        watchdog_s=0.25,
        start_tolerance_rad=1e-3,
        state_endpoint="",
    )
    return msgspec.to_builtins(reply)


# ---------------------------------------------------------------------------- faulty answers
OLD_VERSION = PROTOCOL_VERSION - 1


def garbage(frame: bytes) -> bytes:
    """What a program that is not a bridge answers: bytes that are not msgpack."""
    return b"\xc1HTTP/1.1 400 Bad Request\r\n"


def old_version(frame: bytes) -> bytes:
    """What a bridge of the previous release answers any request of this one: a refusal in its
    own, older envelope."""
    return encode(
        {
            "v": OLD_VERSION,
            "id": "",
            "code": ErrorCode.VERSION_MISMATCH.value,
            "message": f"protocol version {PROTOCOL_VERSION} is not supported; this bridge speaks version {OLD_VERSION}",
            "data": {},
        }
    )


def wrong_result(frame: bytes) -> bytes:
    """A reply of the right version to the right request whose result lacks its fields."""
    request = decode_request(frame)
    return encode_reply(Reply(request.request_id, ErrorCode.OK, "", {"nonsense": True}))


FAULTY_STATES: dict[str, bytes] = {
    "garbage": garbage(b""),
    "old-version": encode({"v": OLD_VERSION, "time_s": 0.0}),
    "wrong-result": encode({"v": PROTOCOL_VERSION, "nonsense": True}),
}
"""What each faulty bridge's state stream sends."""

FAULTY_ANSWERS: dict[str, Answer] = {"garbage": garbage, "old-version": old_version, "wrong-result": wrong_result}
"""Each faulty answer, by name."""

EXPECTED_MESSAGE = {
    "garbage": "answered a message that is not a valid reply: not a msgpack map",
    "old-version": f"speaks protocol {OLD_VERSION}, this app needs {PROTOCOL_VERSION}: update the bridge",
    "wrong-result": "answered a message that is not a valid reply: its {command} result does not fit the protocol",
}
"""What the application's message says for each faulty answer (``{command}``: the request's)."""


@contextmanager
def publishing(frame: bytes | Callable[[], bytes], bind: str) -> Iterator[str]:
    """A PUB socket bound to ``bind`` that sends ``frame`` (or what ``frame()`` makes then) every
    10 ms, as a bridge's state stream would its states; yields its endpoint."""
    context = zmq.Context()
    pub = context.socket(zmq.PUB)
    pub.setsockopt(zmq.LINGER, 0)
    pub.bind(bind)
    stop = threading.Event()

    def publish() -> None:
        while not stop.wait(0.01):  # the stream's own period
            pub.send(frame() if callable(frame) else frame)

    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    try:
        yield pub.getsockopt_string(zmq.LAST_ENDPOINT)
    finally:
        stop.set()
        thread.join(timeout=2)
        pub.close()
        context.term()
