"""Killing the bridge between a request and its reply, and restarting it."""

from __future__ import annotations

import signal
import threading
import time

import numpy as np
import pytest

from rtgrasp_robot.errors import BridgeConnectionError
from tests.drivers.bridge.conftest import driver_for, start_bridge

pytestmark = pytest.mark.timeout(180)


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
        time.sleep(0.3)  # the gripper moves for over a second; its reply is pending now
        bridge.child.kill(signal.SIGKILL)
        mover.join(timeout=30)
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
            assert driver.description["protocol_version"] == 1
            q = driver.q_rad
            assert q.shape == (7,) and np.all(np.isfinite(q))
            assert driver.gripper_move(0.05, 0.05).success
        finally:
            driver.disconnect()
            restarted.child.terminate()
    finally:
        bridge.child.kill()
