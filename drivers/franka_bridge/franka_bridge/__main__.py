"""``python -m franka_bridge``: serve one Franka arm over ZeroMQ.

Exit codes: 0 on Ctrl-C or SIGTERM, 2 on bad usage, 3 when the SDK is missing, or the robot cannot
be reached or speaks an incompatible server version.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from pathlib import Path
from typing import Protocol

import zmq

from franka_bridge.backend import Backend, BackendError, PylibfrankaBackend
from franka_bridge.checks import LIMITS_BY_MODEL
from franka_bridge.lifetime import die_with_parent
from franka_bridge.panda_py_backend import PandaPyBackend
from franka_bridge.server import BridgeConfig, BridgeServer


class BackendClass(Protocol):
    """How ``main`` makes a backend."""

    def __call__(self, robot_ip: str, *, enforce_realtime: bool) -> Backend: ...


BACKENDS: dict[str, BackendClass] = {"pylibfranka": PylibfrankaBackend, "panda-py": PandaPyBackend}
"""The robot SDKs, by ``--sdk`` name; each class takes ``(robot_ip, *, enforce_realtime)``."""
DEFAULT_SDK_BY_MODEL = {"fr3": "pylibfranka", "panda": "panda-py"}
"""The SDK when ``--sdk`` is not given: a Panda (system 4.x) speaks robot server version 5, which
only libfranka 0.9 (panda-py) speaks; an FR3 speaks 10 (pylibfranka)."""


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, connect to the robot and serve until interrupted."""
    parser = argparse.ArgumentParser(prog="franka-bridge", description=__doc__.splitlines()[0])
    parser.add_argument("--robot-ip", required=True, help="address of the robot (or of franky-sim)")
    parser.add_argument("--model", choices=sorted(LIMITS_BY_MODEL), default="fr3", help="robot model: selects the limits (default fr3)")
    parser.add_argument(
        "--sdk",
        choices=sorted(BACKENDS),
        default=None,
        help="robot SDK: pylibfranka (libfranka >= 0.18, FR3, robot server version 10) or panda-py (libfranka 0.9.2, "
        "Panda system 4.x, server version 5); default: panda-py with --model panda, pylibfranka with --model fr3",
    )
    parser.add_argument("--bind", default="tcp://127.0.0.1:5555", help="command endpoint (default loopback: tcp://127.0.0.1:5555)")
    parser.add_argument("--state-bind", default=None, help="state stream endpoint (default: the command port + 1)")
    parser.add_argument("--read-only", action="store_true", help="serve state only; refuse every motion")
    parser.add_argument("--allow-recovery", action="store_true", help="allow libfranka automatic error recovery")
    parser.add_argument("--watchdog-ms", type=float, default=250.0, help="client silence during a motion before braking [ms]")
    parser.add_argument("--state-rate-hz", type=float, default=200.0, help="state stream rate [Hz] (>= 100)")
    parser.add_argument("--realtime", choices=["enforce", "ignore"], default="enforce", help="libfranka real-time scheduling requirement")
    parser.add_argument("--curve-secret-key", type=Path, help="the bridge's zmq.auth secret key file (enables CurveZMQ)")
    parser.add_argument("--authorized-keys", type=Path, help="folder of authorised client public keys (with --curve-secret-key)")
    parser.add_argument(
        "--parent-pid", type=int, default=None, help="die with this process, the launcher's (Linux; e.g. the physics world's pid)"
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log requests")
    args = parser.parse_args(argv)
    die_with_parent(args.parent_pid)
    if args.state_rate_hz < 100:
        parser.error("--state-rate-hz must be at least 100")
    if args.watchdog_ms <= 0:
        parser.error("--watchdog-ms must be positive")
    if (args.curve_secret_key is None) != (args.authorized_keys is None):
        parser.error("--curve-secret-key and --authorized-keys go together")
    state_endpoint = args.state_bind
    if state_endpoint is None:
        head, _, port = args.bind.rpartition(":")
        if port in ("*", "0"):
            state_endpoint = f"{head}:*"
        elif port.isdigit():
            state_endpoint = f"{head}:{int(port) + 1}"
        else:
            parser.error(f"cannot derive --state-bind from --bind {args.bind!r}; pass it")
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    # The control loop shares the interpreter with the other threads; switch often so it waits little.
    sys.setswitchinterval(0.0002)

    context: zmq.Context = zmq.Context.instance()
    security = None
    if args.curve_secret_key is not None:
        from franka_bridge.security import CurveSecurity

        try:
            security = CurveSecurity(context, args.curve_secret_key, args.authorized_keys)
        except (FileNotFoundError, OSError, ValueError) as error:
            print(f"franka-bridge: error: {error}", file=sys.stderr)
            return 2
    config = BridgeConfig(
        command_endpoint=args.bind,
        state_endpoint=state_endpoint,
        robot_model=args.model,
        limits=LIMITS_BY_MODEL[args.model],
        read_only=args.read_only,
        allow_recovery=args.allow_recovery,
        watchdog_s=args.watchdog_ms / 1000.0,
        state_rate_hz=args.state_rate_hz,
    )
    backend = BACKENDS[args.sdk or DEFAULT_SDK_BY_MODEL[args.model]](args.robot_ip, enforce_realtime=args.realtime == "enforce")
    server = BridgeServer(config, backend, context=context, secure_socket=security)
    try:
        server.start()
    except BackendError as error:
        print(f"franka-bridge: error: {error}", file=sys.stderr)
        return 3
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    command_endpoint, state_endpoint = server.endpoints
    logging.getLogger("franka_bridge").info(
        "serving %s (commands) and %s (state)%s", command_endpoint, state_endpoint, " read-only" if args.read_only else ""
    )
    print(f"franka-bridge ready on {command_endpoint} state {state_endpoint}", flush=True)
    try:
        server.serve(until=stop)
    finally:
        server.close()
        if security is not None:
            security.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
