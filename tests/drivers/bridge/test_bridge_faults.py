"""Faults of the real chain, mid-motion, on franky-sim: the bridge stopped (SIGSTOP) or killed
(SIGKILL), and a slow network (a delay proxy on 127.0.0.1). Each ends with the arm at rest and
the cause named; the session-level faults, with the resume, are in ``test_session_faults.py``."""

from __future__ import annotations

import signal
import threading

import numpy as np
import pytest

from rtgrasp_robot.drivers.bridge.client import StateSubscriber
from rtgrasp_robot.errors import BridgeConnectionError, MotionStoppedError
from rtgrasp_robot.planning.trajectory import plan_joint_motion
from rtgrasp_robot.robot.limits import FR3_LIMITS
from tests.conftest import guard_s
from tests.drivers.bridge.conftest import Bridge, arm_still, driver_for, start_bridge, wait_until
from tests.drivers.delay_proxy import DelayProxy

pytestmark = pytest.mark.timeout(120)


def _swing(driver, name: str, rad: float = 0.5, speed_scale: float = 0.15):
    """A motion of joints 1 and 4 from where the arm holds, there and back within the limits."""
    q0 = driver.q_rad
    step = np.array([rad, 0, 0, -rad * 0.5, 0, 0, 0])
    goal = q0 + (step if q0[0] + rad < FR3_LIMITS.q_max_rad[0] - 0.2 else -step)
    return plan_joint_motion(q0, goal, FR3_LIMITS.scaled(speed_scale), name=name)


def _in_motion(subscriber: StateSubscriber, name: str, progress: float = 0.2) -> bool:
    motion = subscriber.latest(2.0)["motion"]
    return bool(motion) and motion["name"] == name and motion["phase"] == "running" and motion["progress"] > progress


def _assert_at_rest(driver) -> None:
    """The arm comes to rest, and stays there for another window of robot time."""
    assert wait_until(lambda: arm_still(driver)), "the arm came to rest"
    assert arm_still(driver), "and stayed there"


def _execute_in_thread(driver, trajectory) -> tuple[threading.Thread, dict]:
    outcome: dict = {}

    def run() -> None:
        try:
            outcome["record"] = driver.execute(trajectory)
        except BaseException as error:  # noqa: BLE001 - the test inspects it
            outcome["error"] = error

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread, outcome


@pytest.mark.parametrize("sig", [signal.SIGSTOP, signal.SIGKILL], ids=["sigstop", "sigkill"])
def test_a_bridge_stopped_or_killed_mid_motion_is_named_and_the_arm_comes_to_rest(franky_sim, sig):
    bridge = start_bridge(franky_sim, "--allow-recovery")
    healthy: Bridge | None = None
    driver = after = None
    try:
        driver = driver_for(bridge, timeout_s=0.5, retries=2)
        subscriber = StateSubscriber(bridge.state_endpoint)
        trajectory = _swing(driver, f"faulted by {sig.name}")
        thread, outcome = _execute_in_thread(driver, trajectory)
        assert wait_until(lambda: _in_motion(subscriber, trajectory.name)), "the motion got going"
        subscriber.close()
        bridge.child.kill(sig) if sig == signal.SIGKILL else bridge.child.process.send_signal(sig)
        thread.join(timeout=guard_s(30.0))
        error = outcome.get("error")
        assert isinstance(error, BridgeConnectionError), outcome
        assert f"lost the franka bridge at {bridge.endpoint}: it stopped answering within 1 s" in str(error), str(error)
        assert "process stopped or killed" in str(error)
        driver.disconnect()
        driver = None
        if sig == signal.SIGSTOP:
            bridge.child.process.send_signal(signal.SIGCONT)  # it wakes to a silent client: its watchdog brakes
            after = driver_for(bridge)
            assert wait_until(lambda: after.state()["motion"]["phase"] in ("stopped", "failed")), after.state()["motion"]
            motion = after.state()["motion"]
            assert motion["name"] == trajectory.name and motion["progress"] < 1.0, motion
        else:
            healthy = start_bridge(franky_sim, "--allow-recovery")
            after = driver_for(healthy)
        _assert_at_rest(after)
    finally:
        for d in (driver, after):
            if d is not None:
                d.disconnect()
        if bridge.child.process.poll() is None:
            bridge.child.process.send_signal(signal.SIGCONT)
        bridge.child.kill()
        if healthy is not None:
            healthy.child.terminate()


def test_a_50_ms_delay_each_way_leaves_motions_whole_and_one_past_the_watchdog_is_braked_and_named(franky_sim):
    bridge = start_bridge(franky_sim, "--allow-recovery")
    try:
        for delay_s, whole in ((0.05, True), (0.2, False)):
            with DelayProxy(bridge.endpoint, delay_s) as commands, DelayProxy(bridge.state_endpoint, delay_s) as states:
                # the first request waits for ZeroMQ's handshake too, about three one-way trips
                driver = driver_for(Bridge(commands.endpoint, states.endpoint, bridge.child, bridge.robot_ip), timeout_s=1.0 + 10 * delay_s)
                try:
                    driver.state(timeout_s=guard_s(10.0))  # the stream's first message, after its handshake
                    trajectory = _swing(driver, f"delayed {delay_s * 1000:g} ms", rad=0.2, speed_scale=0.2)
                    if whole:
                        record = driver.execute(trajectory)
                        assert record.completed and driver.client.rebuilds == 0
                        assert commands.chunks > 10, "the requests went through the proxy"
                    else:
                        with pytest.raises(
                            MotionStoppedError,
                            match=r"the bridge braked 'delayed 200 ms' \(no request from the client for 250 ms \(watchdog\)\)",
                        ):
                            driver.execute(trajectory)
                    _assert_at_rest(driver)
                finally:
                    driver.disconnect()
    finally:
        bridge.child.terminate()
