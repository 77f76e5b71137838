"""The bridge driver's hold runs on the robot's clock, which a simulator may run faster or slower
than the wall clock (a fake bridge on real loopback sockets; no simulator needed)."""

from __future__ import annotations

import time

import numpy as np
import pytest
from franka_bridge.messages import State
from franka_bridge.protocol import Command, ErrorCode, Reply, encode_state

from rtgrasp_robot.drivers.bridge.bridge_driver import BridgeDriver
from rtgrasp_robot.errors import DriverError
from tests.conftest import HOME_Q_RAD
from tests.drivers.fake_bridge import answering, hello_data, publishing

HOLD_S = 0.2


class RobotClock:
    """A robot clock that runs ``rate`` times as fast as the wall clock (0: stopped)."""

    def __init__(self, rate: float) -> None:
        self.rate = rate
        self.start_s = time.monotonic()

    def state_frame(self) -> bytes:
        time_s = 5.0 + self.rate * (time.monotonic() - self.start_s)
        q = [float(v) for v in HOME_Q_RAD]
        state = State(time_s, q, [0.0] * 7, q, np.eye(4).ravel().tolist(), 0.08, "Idle", None, "", False, time.time())
        return encode_state(state)


def _answer(request):
    data = hello_data() if request.command is Command.HELLO else {"motion": None, "was_moving": False}
    return Reply(request.request_id, ErrorCode.OK, "", data)


def _held_s(clock: RobotClock, duration_s: float) -> float:
    with answering(_answer) as (endpoint, _), publishing(clock.state_frame, "tcp://127.0.0.1:*") as state_endpoint:
        driver = BridgeDriver(endpoint, state_endpoint=state_endpoint)
        driver.connect()
        try:
            start_s = driver.robot_time_s
            driver.wait(duration_s)
            return driver.robot_time_s - start_s
        finally:
            driver.disconnect()


def test_a_hold_on_a_slow_robot_clock_waits_for_it() -> None:
    assert _held_s(RobotClock(0.25), HOLD_S) >= HOLD_S  # a wall-clock hold would hold 0.05 s of it


def test_a_hold_on_a_fast_robot_clock_ends_when_it_has_run_the_duration() -> None:
    held_s = _held_s(RobotClock(5.0), HOLD_S)
    assert HOLD_S <= held_s < 5.0 * HOLD_S  # a wall-clock hold would hold 1 s of it


def test_a_robot_clock_that_stops_fails_the_hold_naming_it() -> None:
    with pytest.raises(DriverError, match=r"the robot's clock advanced 0.000 s of a 0.050 s hold in 10 times as long"):
        _held_s(RobotClock(0.0), 0.05)
