"""The bridge driver against a real bridge on franky-sim: tracking, refusals, gripper, watchdog, fuzz."""

from __future__ import annotations

import signal
import sys
import threading
import time

import msgpack
import numpy as np
import pytest
import zmq
from franka_bridge.protocol import (
    PROTOCOL_VERSION,
    Command,
    ErrorCode,
    decode_reply,
    encode_request,
    new_request,
    pack_array,
    unpack_array,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rtgrasp_robot.drivers.bridge.client import StateSubscriber
from rtgrasp_robot.errors import MotionStoppedError, TrajectoryRejectedError
from rtgrasp_robot.planning.trajectory import plan_joint_motion
from rtgrasp_robot.robot.limits import FR3_LIMITS
from tests.conftest import guard_s
from tests.drivers.bridge.conftest import driver_for, spawn, wait_until, watch_robot_time

pytestmark = [pytest.mark.slow, pytest.mark.timeout(180)]  # franky-sim and a bridge, as children

JOINT_TRACKING_ATOL = 0.01  # rad
# franky-sim's joint PD has kv/kp = 0.1 s, so its steady lag is 0.1 s * velocity: motions whose
# tracking we check stay below 0.08 rad/s.
TRACKING_SPEED_FACTOR = 0.03
REST_VELOCITY_RAD_S = 0.02
REST_WINDOW = 10  # states (50 ms at 200 Hz)
STOP_DEADLINE_S = 0.5
# franky-sim's joint PD (kv/kp = 0.1 s) lets the measured arm trail the command that has already
# stopped; we allow it this much longer to settle below REST_VELOCITY_RAD_S.
SIM_SETTLING_S = 0.5
WATCH_AFTER_KILL_S = 3.0  # of robot time
# The state stream runs at 200 Hz; on a loaded 2-core machine we require a quarter of that.
MIN_STREAM_RATE_HZ = 50.0


@pytest.fixture(scope="module")
def driver(bridge):
    d = driver_for(bridge)
    yield d
    d.disconnect()


def settle(driver, timeout_s: float = 5.0) -> np.ndarray:
    """Wait until franky-sim's PD has caught up with the last command; returns q [rad]."""
    deadline = time.monotonic() + timeout_s
    previous = driver.q_measured_rad
    while time.monotonic() < deadline:
        time.sleep(0.05)
        q = driver.q_measured_rad
        if np.abs(q - previous).max() < 5e-5:  # rad per 50 ms
            break
        previous = q
    return driver.q_rad


def _collect(subscriber: StateSubscriber, stop: threading.Event, into: list) -> None:
    while not stop.is_set():
        try:
            into.append(subscriber.latest(0.5))
        except Exception:  # noqa: BLE001 - the test checks what was collected
            return


def test_uploaded_trajectory_tracks_and_streams_q(driver, bridge):
    q0 = driver.q_rad
    goal = q0 + np.array([0.08, 0.0, 0.0, 0.08, 0.0, 0.0, 0.0])
    trajectory = plan_joint_motion(q0, goal, FR3_LIMITS.scaled(TRACKING_SPEED_FACTOR), name="track")
    streamed: list[dict] = []
    stop = threading.Event()
    subscriber = StateSubscriber(bridge.state_endpoint)
    collector = threading.Thread(target=_collect, args=(subscriber, stop, streamed))
    collector.start()
    try:
        record = driver.execute(trajectory)
    finally:
        stop.set()
        collector.join()
        subscriber.close()
    assert record.completed
    n = len(trajectory.q_rad)
    # The bridge indexes the trajectory by robot time, so a missed cycle skips a sample.
    elapsed_s = record.robot_time_s - record.robot_time_s[0]
    rows = np.minimum(np.round(elapsed_s / trajectory.dt_s).astype(int), n - 1)
    tracking = np.abs(record.q_rad - trajectory.q_rad[rows]).max()
    assert tracking < JOINT_TRACKING_ATOL, f"tracking error {tracking:.4f} rad"
    assert elapsed_s[-1] >= trajectory.duration_s - 2 * trajectory.dt_s
    assert np.abs(driver.q_measured_rad - goal).max() < JOINT_TRACKING_ATOL
    running = [s for s in streamed if s["motion"] and s["motion"]["phase"] == "running" and s["motion"]["name"] == "track"]
    assert len(running) >= MIN_STREAM_RATE_HZ * trajectory.duration_s, f"{len(running)} states in {trajectory.duration_s:.2f} s"
    streamed_q = np.array([s["q_rad"] for s in running])
    streamed_t = np.array([s["time_s"] for s in running])
    expected = np.array([record.q_rad[np.argmin(np.abs(record.robot_time_s - t))] for t in streamed_t])
    assert np.abs(streamed_q - expected).max() < 1e-4, "the stream carries the executed q(t)"
    assert streamed_q[-1, 0] - streamed_q[0, 0] > 0.02, "the streamed q moved"


@pytest.mark.parametrize("problem", ["velocity", "start"])
def test_bad_trajectory_is_refused_before_any_motion(driver, problem):
    q0 = settle(driver)
    if problem == "velocity":
        trajectory = plan_joint_motion(q0, q0 + 0.3, FR3_LIMITS.scaled(0.2), name="too-fast")
        q = trajectory.q_rad.copy()
        q[len(q) // 2 :, 2] += 0.01  # a 10 mrad step in one cycle: 10 rad/s
        trajectory = type(trajectory)("too-fast", trajectory.dt_s, q, trajectory.dq_rad_s, trajectory.ddq_rad_s2)
        expected = "velocity"
    else:
        start = q0.copy()
        start[1] += 0.1
        trajectory = plan_joint_motion(start, start + 0.05, FR3_LIMITS.scaled(0.2), name="off-start")
        expected = "starts 0.1"
    with pytest.raises(TrajectoryRejectedError, match=expected):
        driver.execute(trajectory)
    watch_robot_time(driver, 0.2)
    assert np.abs(driver.q_rad - q0).max() < 1e-6, "the command did not change"
    assert np.abs(driver.q_measured_rad - q0).max() < 2e-3
    motion = driver.state()["motion"]  # None until this bridge has run a motion
    assert motion is None or motion["name"] not in ("too-fast", "off-start")


def test_gripper_move_reports_width(driver):
    event = driver.gripper_move(0.06, 0.05)
    assert event.success
    assert abs(event.width_m - 0.06) < 0.003
    assert wait_until(lambda: abs(driver.gripper_width_m - event.width_m) < 0.002), "the state stream shows the width"
    assert event.end_time_s > event.start_time_s


@pytest.mark.parametrize("epsilon_m", [0.005])  # tighter: franky-sim answers kFail, which libfranka raises as CommandException
def test_gripper_grasp_reports_the_width_and_libfrankas_verdict(driver, epsilon_m):
    driver.gripper_move(0.06, 0.05)
    event = driver.gripper_grasp(0.03, 20.0, speed_m_s=0.05, epsilon_inner_m=epsilon_m, epsilon_outer_m=epsilon_m)
    assert event.width_m < 0.06 - 0.01, "the fingers closed"
    # franky-sim's world has nothing between the fingers; its verdict follows libfranka's rule.
    assert event.success == (0.03 - epsilon_m <= event.width_m <= 0.03 + epsilon_m), event


def test_stop_brakes_a_running_motion_within_the_limits(driver):
    q0 = settle(driver)
    trajectory = plan_joint_motion(q0, q0 + np.array([0.0, 0.0, 0.4, 0.0, 0.0, 0.0, 0.0]), FR3_LIMITS.scaled(0.2), name="to-stop")
    outcome: dict = {}

    def run() -> None:
        try:
            driver.execute(trajectory)
        except MotionStoppedError as error:
            outcome["stopped"] = error

    mover = threading.Thread(target=run)
    mover.start()
    deadline = time.monotonic() + guard_s(30.0)
    while time.monotonic() < deadline:
        motion = driver.state()["motion"]
        if motion and motion["name"] == "to-stop" and motion["progress"] > 0.3:
            break
        time.sleep(0.01)
    driver.stop()
    mover.join(timeout=guard_s(30.0))
    assert "stopped" in outcome, "execute raised MotionStoppedError"
    record = driver.last_record
    assert not record.completed
    result = driver.client.call(Command.RESULT, {"seq": driver._next_seq - 1})
    assert result["motion"]["reason"] == "stop requested"
    t = unpack_array(result["t_s"], columns=1, max_rows=10**6)[:, 0]
    commanded = unpack_array(result["q_commanded_rad"], columns=7, max_rows=10**6)
    dq = np.diff(commanded, axis=0) / np.diff(t)[:, None]
    assert np.all(np.abs(dq) <= FR3_LIMITS.dq_max_rad_s * (1 + 1e-6))
    assert np.abs(dq[-1]).max() < 1e-3, "the command ends at rest"
    assert commanded[-1, 2] - q0[2] < 0.4 - 0.05, "it stopped well short of the goal"


def test_a_retried_motion_request_never_runs_twice(driver):
    q0 = settle(driver)
    trajectory = plan_joint_motion(q0, q0 + np.array([0, 0, 0, 0, 0, 0, 0.05]), FR3_LIMITS.scaled(0.1), name="once")
    seq = driver._next_seq
    driver._next_seq += 1
    request = new_request(
        Command.EXECUTE,
        {"session": driver._session, "seq": seq, "name": "once", "dt_s": 0.001, "q_rad": pack_array(trajectory.q_rad)},
        timeout_s=10,
    )
    first = driver.client.send(request, 5.0)
    second = driver.client.send(request, 5.0)
    assert first.data["duplicate"] is False
    assert second.data["duplicate"] is True
    while driver.client.call(Command.HEARTBEAT)["motion"]["phase"] == "running":
        time.sleep(0.05)
    result = driver.client.call(Command.RESULT, {"seq": seq})
    assert result["motion"]["phase"] == "done"
    settle(driver)
    assert np.abs(driver.q_measured_rad - trajectory.q_rad[-1]).max() < JOINT_TRACKING_ATOL


KILLED_CLIENT = """
import sys, numpy as np
from rtgrasp_robot.drivers.bridge.bridge_driver import BridgeDriver
from rtgrasp_robot.planning.trajectory import plan_joint_motion
from rtgrasp_robot.robot.limits import FR3_LIMITS
d = BridgeDriver(sys.argv[1], state_endpoint=sys.argv[2]); d.connect()
q0 = d.q_rad
d.execute(plan_joint_motion(q0, q0 + np.array([0.6, 0, 0, 0.4, 0, 0, 0]), FR3_LIMITS.scaled(0.15), name="killed"))
"""


def test_killing_the_client_mid_motion_brakes_to_rest(driver, bridge):
    q_before = settle(driver)
    subscriber = StateSubscriber(bridge.state_endpoint)
    client = spawn([sys.executable, "-c", KILLED_CLIENT, bridge.endpoint, bridge.state_endpoint])
    try:
        deadline = time.monotonic() + guard_s(60.0)
        while time.monotonic() < deadline:
            state = subscriber.latest(2.0)
            motion = state["motion"]
            if motion and motion["name"] == "killed" and motion["phase"] == "running" and motion["progress"] > 0.3:
                break
        else:
            pytest.fail("the client's motion never got going:\n" + client.output)
        client.kill(signal.SIGKILL)
        # Rest is timed on the robot's clock, from its last state before the kill: a loaded machine
        # slows the simulated robot and this test alike, and wall time would count both.
        killed_at_s = state["time_s"]
        states = []
        hang_guard = time.monotonic() + guard_s(60.0)
        while not states or states[-1]["time_s"] - killed_at_s < WATCH_AFTER_KILL_S:
            assert time.monotonic() < hang_guard, "the state stream stopped"
            states.append(subscriber.latest(1.0))
    finally:
        client.kill()
        subscriber.close()
    dq = np.array([s["dq_rad_s"] for s in states])
    q = np.array([s["q_rad"] for s in states])
    robot_t = np.array([s["time_s"] for s in states])
    assert np.abs(dq[0]).max() > 0.1, "the arm was moving when the client died"
    # Rest is judged on q(t) over windows of REST_WINDOW states: franky-sim reports a nonzero dq
    # for a wrist joint whose position does not change, so its dq alone cannot say "at rest".
    speed = np.abs(q[REST_WINDOW:] - q[:-REST_WINDOW]).max(axis=1) / np.maximum(robot_t[REST_WINDOW:] - robot_t[:-REST_WINDOW], 1e-3)
    at_rest = speed < REST_VELOCITY_RAD_S
    first_rest = int(np.argmax(at_rest))
    trace = [f"{t - killed_at_s:.2f}s:{v:.3f}" for t, v in zip(robot_t[REST_WINDOW::20], speed[::20])]
    assert at_rest[first_rest] and np.all(at_rest[first_rest:]), f"the arm came to rest and stayed there; speed over time: {trace}"
    rest_after_s = robot_t[first_rest] - killed_at_s
    assert rest_after_s < STOP_DEADLINE_S + SIM_SETTLING_S, f"at rest {rest_after_s:.3f} s of robot time after the kill: {trace}"
    assert np.all(np.abs(dq) <= FR3_LIMITS.dq_max_rad_s), "velocities stay within the limits while braking"
    assert np.abs(q[first_rest:] - q[-1]).max() < JOINT_TRACKING_ATOL, "no further motion after the stop (bar the sim PD settling)"
    assert np.abs(q[-1] - q_before).max() > 0.05
    status = driver.client.call(Command.HEARTBEAT)["motion"]
    assert status["name"] == "killed" and status["phase"] == "stopped" and "watchdog" in status["reason"]
    result = driver.client.call(Command.RESULT, {"seq": status["seq"]})
    t = unpack_array(result["t_s"], columns=1, max_rows=10**6)[:, 0]
    commanded = unpack_array(result["q_commanded_rad"], columns=7, max_rows=10**6)
    commanded_dq = np.diff(commanded, axis=0) / np.diff(t)[:, None]
    assert np.all(np.abs(commanded_dq) <= FR3_LIMITS.dq_max_rad_s * (1 + 1e-6)), "commanded velocities within limits"
    # The commanded motion ends (its last cycle commands rest) within 500 ms of the kill, on the
    # robot clock (franky-sim's clock runs slower than the wall clock when the machine is loaded).
    brake_end_s = t[-1] - killed_at_s
    assert brake_end_s < STOP_DEADLINE_S, f"the commanded brake ended {brake_end_s:.3f} s (robot clock) after the kill"
    # A live client moves the arm again.
    back = driver.execute(plan_joint_motion(settle(driver), q_before, FR3_LIMITS.scaled(0.15), name="back"))
    assert back.completed


def _raw_call(endpoint: str, frames: list[bytes], timeout_s: float = 3.0):
    socket = zmq.Context.instance().socket(zmq.REQ)
    socket.setsockopt(zmq.LINGER, 0)
    socket.connect(endpoint)
    try:
        socket.send_multipart(frames)
        if not socket.poll(int(timeout_s * 1000)):
            return None
        return decode_reply(socket.recv())
    finally:
        socket.close()


def test_oversized_wrong_version_and_multipart_messages_get_error_replies(bridge):
    assert _raw_call(bridge.endpoint, [b"x" * (9 * 1024 * 1024)]).code is ErrorCode.TOO_LARGE
    wrong = msgpack.packb({"v": PROTOCOL_VERSION + 1, "id": "a", "cmd": "hello", "deadline": time.time() + 5, "args": {}})
    reply = _raw_call(bridge.endpoint, [wrong])
    assert reply.code is ErrorCode.VERSION_MISMATCH and "version" in reply.message
    assert _raw_call(bridge.endpoint, [b"\x81", b"\x82"]).code is ErrorCode.MALFORMED
    truncated = encode_request(new_request(Command.HELLO, {"protocol_version": PROTOCOL_VERSION}, timeout_s=5))[:-3]
    assert _raw_call(bridge.endpoint, [truncated]).code is ErrorCode.MALFORMED
    expired = new_request(Command.EXECUTE, {"seq": 10**9}, timeout_s=-1.0)
    assert _raw_call(bridge.endpoint, [encode_request(expired)]).code is ErrorCode.EXPIRED


_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**63), 2**63 - 1) | st.floats() | st.text(max_size=20) | st.binary(max_size=64),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=12,
)
_envelopes = st.fixed_dictionaries(
    {},
    optional={
        "v": st.sampled_from([PROTOCOL_VERSION, 0, 2, "1", None]),
        "id": st.text(max_size=80) | st.integers(-(2**63), 2**63 - 1),
        "cmd": st.sampled_from([c.value for c in Command] + ["launch", ""]) | st.text(max_size=10),
        "deadline": st.floats() | st.just(time.time() + 3600) | st.text(max_size=5),
        "args": st.dictionaries(
            st.sampled_from(["seq", "name", "dt_s", "q_rad", "width_m", "speed_m_s", "protocol_version"]), _values, max_size=5
        )
        | _values,
    },
)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(frame=st.binary(max_size=256) | _envelopes.map(lambda e: msgpack.packb(e, use_bin_type=True)))
def test_fuzzed_messages_get_an_error_reply_and_the_bridge_keeps_serving(bridge, frame):
    reply = _raw_call(bridge.endpoint, [frame])
    assert reply is not None, "every message gets a reply"
    if reply.code is ErrorCode.OK:
        assert reply.request_id, "only a well-formed request succeeds"
    hello = _raw_call(bridge.endpoint, [encode_request(new_request(Command.HELLO, {"protocol_version": PROTOCOL_VERSION}, timeout_s=5))])
    assert hello.ok
