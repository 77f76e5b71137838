"""Ask a Franka robot for the URDF it serves (libfranka >= 0.15, robot server version >= 10).

Since libfranka 0.15 the robot's own kinematic model travels over the libfranka TCP command
protocol (``GetRobotModel``), but pylibfranka does not hand the text to Python. This module
speaks the two commands it needs on a short-lived connection, before the SDK connects (the robot
serves one client at a time):

- every message starts with a little-endian header ``uint32 command, uint32 command_id,
  uint32 size`` (size includes the 12-byte header);
- ``Connect`` (command 0) sends ``uint16 version, uint16 udp_port`` (a throw-away UDP socket
  receives the state stream meanwhile); the reply is
  ``uint16 status, uint16 server_version`` plus padding (status 0: accepted);
- ``GetRobotModel`` (command 11) sends nothing; the reply is ``uint8 status`` followed by the
  URDF text, to the end of the message.

This is the layout franky-sim implements, and the tests fetch franky-sim's FR3 URDF with it; it
has not been run against a real robot here. Any failure returns ``None`` with the reason, and
the bridge then serves without a URDF, as it does for older systems.
"""

from __future__ import annotations

import socket
import struct

COMMAND_PORT = 1337
CONNECT = 0
GET_ROBOT_MODEL = 11
HEADER = struct.Struct("<III")
ROBOT_SERVER_VERSION = 10
MAX_URDF_BYTES = 4 * 1024 * 1024


def _receive(sock: socket.socket, size: int) -> bytes:
    data = b""
    while len(data) < size:
        chunk = sock.recv(size - len(data))
        if not chunk:
            raise ConnectionError("the robot closed the connection")
        data += chunk
    return data


def _exchange(sock: socket.socket, command: int, command_id: int, payload: bytes) -> bytes:
    sock.sendall(HEADER.pack(command, command_id, HEADER.size + len(payload)) + payload)
    reply_command, reply_id, size = HEADER.unpack(_receive(sock, HEADER.size))
    if (reply_command, reply_id) != (command, command_id):
        raise ConnectionError(f"reply to command {reply_command} id {reply_id}, expected {command} id {command_id}")
    if not HEADER.size <= size <= HEADER.size + MAX_URDF_BYTES:
        raise ConnectionError(f"reply of {size} bytes")
    return _receive(sock, size - HEADER.size)


def fetch_robot_urdf(robot_ip: str, *, timeout_s: float = 3.0, version: int = ROBOT_SERVER_VERSION) -> tuple[str | None, str]:
    """The URDF the robot at ``robot_ip`` serves.

    Args:
        robot_ip: The robot's (or franky-sim's) address.
        timeout_s: Connect and per-reply timeout [s].
        version: The robot server protocol version to announce.

    Returns:
        ``(urdf, "")`` on success, or ``(None, reason)``.
    """
    try:
        with (
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as states,
            socket.create_connection((robot_ip, COMMAND_PORT), timeout=timeout_s) as sock,
        ):
            states.bind((sock.getsockname()[0], 0))  # the robot streams its state here while we are connected
            udp_port = states.getsockname()[1]
            status, server_version = struct.unpack("<HH", _exchange(sock, CONNECT, 1, struct.pack("<HH", version, udp_port))[:4])
            if status != 0:
                return None, f"the robot refused the connection (status {status}, server version {server_version})"
            reply = _exchange(sock, GET_ROBOT_MODEL, 2, b"")
    except (OSError, ConnectionError, struct.error) as error:
        return None, f"cannot ask {robot_ip} for its URDF: {error}"
    if not reply or reply[0] != 0:
        return None, f"the robot does not serve its URDF (status {reply[0] if reply else 'none'})"
    text = reply[1:].decode("utf-8", errors="replace")
    if "<robot" not in text:
        return None, "the robot's model reply is not a URDF"
    return text, ""
