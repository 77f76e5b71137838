"""CurveZMQ for the bridge: server keys from ``zmq.auth`` key files, a ZAP authenticator that
admits only the client public keys in one folder, and a socket monitor that logs failed handshakes.

Without the authenticator, CURVE encrypts but admits any client that knows the server's public
key; with it, only holders of an authorised client secret key can command the arm.
"""

from __future__ import annotations

import logging
import threading
from pathlib import Path

import zmq
import zmq.auth
from zmq.auth.thread import ThreadAuthenticator
from zmq.utils.monitor import recv_monitor_message

log = logging.getLogger("franka_bridge.security")

_FAILED_EVENTS = {
    getattr(zmq, name): name
    for name in ("EVENT_HANDSHAKE_FAILED_NO_DETAIL", "EVENT_HANDSHAKE_FAILED_PROTOCOL", "EVENT_HANDSHAKE_FAILED_AUTH")
    if hasattr(zmq, name)
}


class CurveSecurity:
    """Encrypts and authenticates every bridge socket.

    Args:
        context: The context the bridge's sockets belong to.
        server_secret_key_file: ``zmq.auth`` secret key file of the bridge (``*.key_secret``).
        authorized_keys_dir: Folder of authorised client public key files (``*.key``).

    Raises:
        FileNotFoundError: A key file or the folder is missing.
    """

    def __init__(self, context: zmq.Context, server_secret_key_file: Path, authorized_keys_dir: Path) -> None:
        if not Path(authorized_keys_dir).is_dir():
            raise FileNotFoundError(f"authorised client keys folder not found: {authorized_keys_dir}")
        self.public_key, self.secret_key = zmq.auth.load_certificate(str(server_secret_key_file))
        if self.secret_key is None:
            raise FileNotFoundError(f"{server_secret_key_file} holds no secret key; pass the .key_secret file")
        self._authenticator = ThreadAuthenticator(context, log=logging.getLogger("franka_bridge.zap"))
        self._authenticator.start()
        self._authenticator.configure_curve(domain="*", location=str(authorized_keys_dir))
        self._monitors: list[threading.Thread] = []

    def __call__(self, socket: zmq.Socket) -> None:
        """Make ``socket`` a CURVE server and log its failed handshakes."""
        socket.curve_secretkey = self.secret_key
        socket.curve_publickey = self.public_key
        socket.curve_server = True
        monitor = socket.get_monitor_socket()
        thread = threading.Thread(target=self._watch, args=(monitor,), name="bridge-monitor", daemon=True)
        thread.start()
        self._monitors.append(thread)

    @staticmethod
    def _watch(monitor: zmq.Socket) -> None:
        while True:
            try:
                event = recv_monitor_message(monitor)
            except zmq.ZMQError:
                return
            if event["event"] in _FAILED_EVENTS:
                log.warning(
                    "refused a client: %s (%s) from %s",
                    _FAILED_EVENTS[event["event"]],
                    event["value"],
                    event["endpoint"].decode(errors="replace"),
                )
            elif event["event"] == zmq.EVENT_MONITOR_STOPPED:
                return

    def close(self) -> None:
        """Stop the authenticator."""
        self._authenticator.stop()
