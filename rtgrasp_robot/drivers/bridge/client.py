"""A Lazy Pirate REQ client and a conflated state subscriber for the franka bridge."""

from __future__ import annotations

import logging
import threading
import time
from pathlib import Path
from typing import Any

import zmq
from franka_bridge.messages import check_reply_data, check_state_data
from franka_bridge.protocol import (
    PROTOCOL_VERSION,
    Command,
    ErrorCode,
    ProtocolError,
    Reply,
    Request,
    VersionMismatch,
    decode_reply,
    decode_state,
    encode_request,
    new_request,
)

from rtgrasp_robot.config.inputs import read_curve_key
from rtgrasp_robot.errors import BridgeConnectionError, BridgeError, BridgeReplyError, BridgeVersionError
from rtgrasp_robot.net.zmq_request import request_reply

log = logging.getLogger(__name__)


class CurveKeys:
    """The client side of CurveZMQ.

    Args:
        server_public_key_file: The bridge's public key file (``*.key``).
        client_secret_key_file: This client's secret key file (``*.key_secret``); its public key
            must be in the bridge's authorised keys folder.

    Raises:
        ConfigError: A key file is missing, not a key file, or (the client's) holds no secret key.
    """

    def __init__(self, server_public_key_file: Path, client_secret_key_file: Path) -> None:
        self.server_public_key, _ = read_curve_key(server_public_key_file, secret=False, key="driver.server_public_key")
        self.public_key, self.secret_key = read_curve_key(client_secret_key_file, secret=True, key="driver.client_secret_key")

    def apply(self, socket: zmq.Socket) -> None:
        """Make ``socket`` a CURVE client of the bridge."""
        socket.curve_serverkey = self.server_public_key
        socket.curve_publickey = self.public_key
        socket.curve_secretkey = self.secret_key


class BridgeClient:
    """Request/reply with the bridge, Lazy Pirate style.

    A REQ socket whose peer died is stuck waiting for a reply, so on a timeout the client closes
    it, opens a new one and resends the same request (same id, same motion sequence number: the
    bridge never runs a motion twice). After ``retries`` timeouts the connection counts as lost and
    every later call raises :class:`BridgeConnectionError` until :meth:`open` is called again.

    A reply that is not one (not msgpack, another protocol version, another request's id, a
    result that does not fit the command) makes the link lost as well, at once: whatever sent it
    cannot be trusted with the arm. It raises :class:`BridgeReplyError`, or
    :class:`BridgeVersionError` for another version, and so does every later call.

    Args:
        endpoint: The bridge's command endpoint, e.g. ``"tcp://127.0.0.1:5555"``.
        timeout_s: How long one attempt waits for a reply [s].
        retries: Attempts per request.
        keys: CurveZMQ keys, or ``None`` for a plain connection.
        context: ZeroMQ context (the process's shared one by default).
    """

    def __init__(
        self, endpoint: str, *, timeout_s: float = 1.0, retries: int = 3, keys: CurveKeys | None = None, context: zmq.Context | None = None
    ) -> None:
        if timeout_s <= 0 or retries < 1:
            raise ValueError(f"timeout_s must be positive and retries at least 1; got {timeout_s}, {retries}")
        self.endpoint = endpoint
        self.timeout_s = timeout_s
        self.retries = retries
        self.keys = keys
        self.context = context or zmq.Context.instance()
        self._socket: zmq.Socket | None = None
        self._lost_reason: str | None = None
        self._bad_reply: BridgeReplyError | None = None
        self._answered = False  # whether any valid reply came since this client was made
        self.rebuilds = 0
        """How often the REQ socket was closed and reopened after a timeout."""
        self._lock = threading.RLock()  # a REQ socket carries one request at a time; reentrant for the reopen inside a send
        self._in_flight = False

    def open(self) -> None:
        """Open the REQ socket (it connects lazily; the first request tells whether anyone answers)."""
        with self._lock:
            self.close()
            socket = self.context.socket(zmq.REQ)
            socket.setsockopt(zmq.LINGER, 0)
            if self.keys is not None:
                self.keys.apply(socket)
            socket.connect(self.endpoint)
            self._socket = socket
            self._lost_reason = None
            self._bad_reply = None

    def close(self) -> None:
        """Close the socket; queued requests are dropped. A request in flight on another thread
        ends first (within its deadline): a ZeroMQ socket must not be closed under a thread using it."""
        with self._lock:
            if self._socket is not None:
                self._socket.close(linger=0)
                self._socket = None

    @property
    def in_flight(self) -> bool:
        """Whether a request is being sent or waits for its reply (on any thread)."""
        return self._in_flight

    @property
    def lost(self) -> bool:
        """Whether the last request ran out of retries or got a message that is not a valid reply."""
        return self._lost_reason is not None or self._bad_reply is not None

    def call(self, command: Command, args: dict[str, Any] | None = None, *, timeout_s: float | None = None) -> dict[str, Any]:
        """Send one request and return its reply's data.

        Args:
            command: What to do.
            args: Its arguments.
            timeout_s: Per-attempt timeout [s] (the client's default when ``None``).

        Raises:
            BridgeConnectionError: No reply after all retries, now or on an earlier call.
            BridgeReplyError: A message that is not a valid reply, now or on an earlier call.
            BridgeError: The bridge answered with an error code.
        """
        attempt_s = self.timeout_s if timeout_s is None else timeout_s
        request = new_request(command, args, timeout_s=attempt_s * self.retries)
        return self.send(request, attempt_s).data

    def send(self, request: Request, attempt_s: float) -> Reply:
        """Send ``request`` with retries; returns the successful reply. Thread-safe: requests
        from several threads (a stop during an execute) go one after the other.

        Raises:
            BridgeConnectionError: No reply after all retries.
            BridgeReplyError: A message that is not a valid reply.
            BridgeError: The bridge answered with an error code.
        """
        with self._lock:
            self._in_flight = True
            try:
                return self._send(request, attempt_s)
            finally:
                self._in_flight = False

    def ensure_usable(self) -> None:
        """Check that a request could go out now, before any work that precedes it.

        Raises:
            BridgeConnectionError: An earlier request ran out of retries, or the client is not open.
            BridgeReplyError: An earlier request got a message that is not a valid reply.
        """
        if self._bad_reply is not None:
            raise self._bad_reply
        if self._lost_reason is not None:
            raise BridgeConnectionError(self.endpoint, f"an earlier request got no reply ({self._lost_reason})")
        if self._socket is None:
            raise BridgeConnectionError(self.endpoint, "the client is not open")

    def _send(self, request: Request, attempt_s: float) -> Reply:
        self.ensure_usable()
        frame = encode_request(request)
        for attempt in range(1, self.retries + 1):
            try:
                raw = request_reply(self._socket, frame, attempt_s)
            except BaseException:
                # Interrupted between the request and its reply (Ctrl-C): a REQ socket in that
                # state cannot send again, and the stop that follows must get through.
                self.rebuilds += 1
                self.open()
                raise
            if raw is not None:
                return self._reply_to(request, raw)
            log.warning(
                "no reply to %s from %s within %.3g s (attempt %d of %d; the request may not even have gone out); reopening the socket",
                request.command.value,
                self.endpoint,
                attempt_s,
                attempt,
                self.retries,
            )
            self.rebuilds += 1
            self.open()
        unanswered = f"{request.command.value} unanswered after {self.retries} attempts of {attempt_s:g} s"
        if self._answered:
            self._lost_reason = f"it stopped answering within {self.retries * attempt_s:g} s ({unanswered}; its process stopped or killed, or the network down?)"
        else:
            self._lost_reason = f"{unanswered} (is it running at this address?)"
        raise BridgeConnectionError(self.endpoint, self._lost_reason)

    def _reply_to(self, request: Request, raw: bytes) -> Reply:
        """The successful reply ``raw`` carries for ``request``.

        Raises:
            BridgeReplyError: ``raw`` is not a valid reply to ``request`` (the link is lost from now on).
            BridgeError: A valid reply with an error code.
        """
        try:
            reply = decode_reply(raw)
            if reply.request_id != request.request_id and not (reply.request_id == "" and reply.code is not ErrorCode.OK):
                raise ProtocolError(ErrorCode.MALFORMED, f"it answered request {reply.request_id!r} to request {request.request_id!r}")
            if reply.code is ErrorCode.OK:
                check_reply_data(request.command, reply.data)
        except VersionMismatch as error:
            self._bad_reply = BridgeVersionError(self.endpoint, error.version, PROTOCOL_VERSION)
        except ProtocolError as error:
            self._bad_reply = BridgeReplyError(self.endpoint, f"{error} (the first bytes: {bytes(raw[:24])!r})")
        if self._bad_reply is not None:
            raise self._bad_reply
        self._answered = True
        if reply.code is not ErrorCode.OK:
            raise BridgeError(reply.code.value, reply.message)
        return reply

    def hello(self) -> dict[str, Any]:
        """The handshake: checks the protocol version and returns the bridge's description.

        Raises:
            BridgeVersionError: The bridge speaks another protocol version.
            BridgeReplyError: Its answer is not a valid reply.
            BridgeConnectionError: It does not answer.
        """
        data = self.call(Command.HELLO, {"protocol_version": PROTOCOL_VERSION, "client": "rtgrasp-robot"})
        if data.get("protocol_version") != PROTOCOL_VERSION:
            self._bad_reply = BridgeVersionError(self.endpoint, data.get("protocol_version"), PROTOCOL_VERSION)
            raise self._bad_reply
        return data


class StateSubscriber:
    """The bridge's state stream; keeps only the latest message (ZMQ_CONFLATE).

    Safe to read from several threads: a ZeroMQ socket is not, and two threads polling it at once
    abort the process (libzmq's ``Bad address (src/fq.cpp:56)``), so reads take turns on a lock.
    The lock is reentrant, for a signal handler that reads the state while its thread waits in a read.

    Args:
        endpoint: The bridge's state endpoint.
        keys: CurveZMQ keys, or ``None``.
        context: ZeroMQ context.
    """

    def __init__(self, endpoint: str, *, keys: CurveKeys | None = None, context: zmq.Context | None = None) -> None:
        self.endpoint = endpoint
        self.context = context or zmq.Context.instance()
        socket = self.context.socket(zmq.SUB)
        socket.setsockopt(zmq.CONFLATE, 1)
        socket.setsockopt(zmq.LINGER, 0)
        if keys is not None:
            keys.apply(socket)
        socket.setsockopt(zmq.SUBSCRIBE, b"")
        socket.connect(endpoint)
        self._socket = socket
        self._lock = threading.RLock()

    def latest(self, timeout_s: float = 1.0) -> dict[str, Any]:
        """The newest state, waiting up to ``timeout_s`` [s] for one (another thread's read first).

        Raises:
            BridgeConnectionError: No state within the timeout.
            BridgeVersionError: A state message of another protocol version.
            BridgeReplyError: A message that is not a state message.
        """
        deadline_s = time.monotonic() + timeout_s
        if not self._lock.acquire(timeout=timeout_s):  # another thread has waited as long for one
            raise self._silent(timeout_s)
        try:
            if not self._socket.poll(max(0, int((deadline_s - time.monotonic()) * 1000)), zmq.POLLIN):
                raise self._silent(timeout_s)
            frame = self._socket.recv()
        finally:
            self._lock.release()
        try:
            state = decode_state(frame)
            check_state_data(state)
            return state
        except VersionMismatch as error:
            raise BridgeVersionError(self.endpoint, error.version, PROTOCOL_VERSION) from None
        except ProtocolError as error:
            raise BridgeReplyError(self.endpoint, f"{error} (on its state stream; the first bytes: {frame[:24]!r})") from None

    def _silent(self, timeout_s: float) -> BridgeConnectionError:
        return BridgeConnectionError(
            self.endpoint, f"no state message within {timeout_s:g} s (its process stopped or killed, or the network down?)"
        )

    def close(self) -> None:
        """Close the socket (after a read in progress)."""
        with self._lock:
            self._socket.close(linger=0)
