"""Killing the bridge between a request and its reply, and restarting it."""

from __future__ import annotations

import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from franka_bridge.protocol import PROTOCOL_VERSION

from rtgrasp_robot.errors import BridgeConnectionError
from tests.conftest import guard_s
from tests.drivers.bridge.conftest import driver_for, start_bridge, wait_until, watch_robot_time

pytestmark = [pytest.mark.slow, pytest.mark.timeout(180)]  # franky-sim and a bridge, as children


def test_a_bridge_killed_mid_request_is_a_clear_error_and_a_restarted_one_serves_again(franky_sim):
    bridge = start_bridge(franky_sim)
    driver = None
    try:
        driver = driver_for(bridge, timeout_s=0.5, retries=2)
        width_before = driver.gripper_width_m
        outcome: dict = {}

        def move() -> None:
            started = time.monotonic()
            try:
                driver.gripper_move(0.01 if width_before > 0.04 else 0.07, 0.02)
            except BaseException as error:  # noqa: BLE001 - the test inspects it
                outcome["error"] = error
            outcome["after_s"] = time.monotonic() - started

        mover = threading.Thread(target=move)
        mover.start()
        # the client holds its REQ socket from the send to the reply, and the gripper moves for over a second
        assert wait_until(lambda: driver.client.in_flight), "the gripper request is sent"
        bridge.child.kill(signal.SIGKILL)
        mover.join(timeout=guard_s(30.0))
        error = outcome.get("error")
        assert isinstance(error, BridgeConnectionError), outcome
        assert "unanswered after 2 attempts" in str(error) and bridge.endpoint in str(error)
        assert driver.client.rebuilds == 2, "the REQ socket was rebuilt after each timeout"
        with pytest.raises(BridgeConnectionError, match="an earlier request got no reply"):
            driver.gripper_move(0.04, 0.05)
        driver.disconnect()

        restarted = start_bridge(franky_sim)
        try:
            driver = driver_for(restarted)
            assert driver.description["protocol_version"] == PROTOCOL_VERSION
            q = driver.q_rad
            assert q.shape == (7,) and np.all(np.isfinite(q))
            assert driver.gripper_move(0.05, 0.05).success
        finally:
            driver.disconnect()
            restarted.child.terminate()
    finally:
        bridge.child.kill()


def _keys(folder, name):
    """A zmq.auth key pair in ``folder``; returns the public and secret key files."""
    import zmq.auth

    folder.mkdir(parents=True, exist_ok=True)
    public, secret = zmq.auth.create_certificates(str(folder), name)
    return Path(public), Path(secret)


REFUSALS = {"FAILED_AUTH", "FAILED_NO_DETAIL", "FAILED_PROTOCOL"}  # ZMQ's handshake failures, as the bridge logs them


def refusals(bridge) -> set[str]:
    """The kinds of handshake failure the bridge has logged so far."""
    refused = [line for line in list(bridge.child.lines) if "refused a client" in line]
    return {name for line in refused for name in REFUSALS if name in line}


def test_curve_admits_only_authorised_clients_and_logs_the_others(franky_sim, tmp_path):
    from franka_bridge.protocol import Command

    from rtgrasp_robot.drivers.bridge.client import BridgeClient, CurveKeys

    server_public, server_secret = _keys(tmp_path / "server", "bridge")
    authorised = tmp_path / "authorized"
    authorised.mkdir()
    client_public, client_secret = _keys(tmp_path / "client", "workstation")
    (authorised / "workstation.key").write_bytes(client_public.read_bytes())
    _, stranger_secret = _keys(tmp_path / "stranger", "stranger")
    impostor_public, _ = _keys(tmp_path / "impostor", "impostor")

    bridge = start_bridge(franky_sim, "--curve-secret-key", str(server_secret), "--authorized-keys", str(authorised))
    try:
        good = BridgeClient(bridge.endpoint, timeout_s=3.0, retries=1, keys=CurveKeys(server_public, client_secret))
        good.open()
        assert good.hello()["protocol_version"] == PROTOCOL_VERSION
        good.close()
        attempts = {
            "unknown client key": CurveKeys(server_public, stranger_secret),
            "wrong server key": CurveKeys(impostor_public, client_secret),
            "no encryption": None,
        }
        for keys in attempts.values():
            client = BridgeClient(bridge.endpoint, timeout_s=1.0, retries=1, keys=keys)
            client.open()
            with pytest.raises(BridgeConnectionError):
                client.call(Command.STOP)
            client.close()
        wait_until(lambda: refusals(bridge) == REFUSALS, timeout_s=guard_s(10.0))  # the bridge logs them as it refuses
    finally:
        bridge.child.terminate()
    events = refusals(bridge)
    # unknown client key -> ZAP denies (AUTH); wrong server key -> the server cannot read the
    # client's HELLO (NO_DETAIL); no encryption -> mechanism mismatch (PROTOCOL).
    assert events == REFUSALS, bridge.child.output[-3000:]


def test_a_read_only_bridge_serves_state_and_refuses_motion(franky_sim):
    from rtgrasp_robot.errors import BridgeError
    from rtgrasp_robot.planning.trajectory import plan_joint_motion
    from rtgrasp_robot.robot.limits import FR3_LIMITS

    bridge = start_bridge(franky_sim, "--read-only")
    driver = None
    try:
        driver = driver_for(bridge)
        assert driver.description["read_only"] is True
        q0 = driver.q_rad
        assert driver.state()["read_only"] is True
        with pytest.raises(BridgeError, match="READ_ONLY"):
            driver.execute(plan_joint_motion(q0, q0 + 0.05, FR3_LIMITS.scaled(0.2)))
        with pytest.raises(BridgeError, match="READ_ONLY"):
            driver.gripper_move(0.05, 0.05)
        watch_robot_time(driver, 0.2)
        assert np.abs(driver.q_rad - q0).max() < 1e-6
    finally:
        if driver is not None:
            driver.disconnect()
        bridge.child.terminate()
