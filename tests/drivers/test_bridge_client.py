"""The bridge client's REQ socket after an interrupted request (no simulator needed)."""

from __future__ import annotations

import sys
import threading

import pytest
import zmq
from franka_bridge.protocol import Command, ErrorCode, Reply, Request

from rtgrasp_robot.drivers.bridge.client import BridgeClient
from rtgrasp_robot.errors import BridgeConnectionError
from tests.conftest import REPO, run_child
from tests.drivers.fake_bridge import answering, hello_data

NO_MOTION = {"motion": None, "was_moving": False}
"""A bridge at rest answers ``heartbeat`` and ``stop`` with this."""


@pytest.fixture
def bridge_stand_in():
    """A stand-in that answers every request as a bridge at rest answers ``heartbeat`` and ``stop``."""
    with answering(lambda request: Reply(request.request_id, ErrorCode.OK, "", NO_MOTION)) as (endpoint, _):
        yield endpoint


def test_a_request_interrupted_by_ctrl_c_leaves_a_socket_that_can_send_the_stop(bridge_stand_in, monkeypatch):
    client = BridgeClient(bridge_stand_in, timeout_s=1.0, retries=2)
    client.open()
    assert client.call(Command.HEARTBEAT) == NO_MOTION
    original_poll = zmq.Socket.poll

    def interrupted(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(zmq.Socket, "poll", interrupted)
    with pytest.raises(KeyboardInterrupt):
        client.call(Command.HEARTBEAT)
    monkeypatch.setattr(zmq.Socket, "poll", original_poll)
    assert client.call(Command.STOP) == NO_MOTION, "the stop after Ctrl-C goes through"
    assert client.rebuilds == 1
    client.close()


def test_a_request_that_cannot_even_be_sent_times_out_and_the_retry_gets_through(bridge_stand_in):
    """A REQ socket with no peer (a failed CurveZMQ handshake, a dropped pipe) blocks a plain send forever."""
    client = BridgeClient(bridge_stand_in, timeout_s=0.2, retries=2)
    client.open()
    client._socket.disconnect(bridge_stand_in)
    assert client.call(Command.HEARTBEAT) == NO_MOTION
    assert client.rebuilds == 1, "the first attempt timed out unsent, and the reopened socket got the reply"
    client.close()


def test_a_client_whose_requests_never_go_out_loses_the_connection(bridge_stand_in):
    client = BridgeClient(bridge_stand_in, timeout_s=0.1, retries=1)
    client.open()
    client._socket.disconnect(bridge_stand_in)
    with pytest.raises(BridgeConnectionError, match="unanswered after 1 attempts"):
        client.call(Command.HEARTBEAT)
    assert client.lost
    client.close()


def test_closing_the_client_waits_for_the_request_in_flight_on_another_thread():
    """Closing a ZeroMQ socket under a thread that polls it can abort the process, so close()
    takes the request's turn: it returns once the request has ended, here by its deadline."""
    received = threading.Event()

    def silent(request: Request) -> Reply | None:
        received.set()
        return None

    outcome: list[BridgeConnectionError] = []

    def heartbeat() -> None:
        try:
            client.call(Command.HEARTBEAT)
        except BridgeConnectionError as error:  # the deadline ends the request; anything else fails the thread
            outcome.append(error)

    with answering(silent) as (endpoint, _):
        client = BridgeClient(endpoint, timeout_s=1.0, retries=1)
        client.open()
        caller = threading.Thread(target=heartbeat)
        caller.start()
        assert received.wait(10.0), "the request reached the stand-in"
        client.close()
        assert not caller.is_alive(), "close() returned while the request was still in flight"
        caller.join()
    assert len(outcome) == 1, "the request ended by its deadline, as a lost connection"
    assert client._socket is None


@pytest.fixture
def bridge_that_stops_answering():
    """A stand-in that answers the handshake and nothing after it, like a bridge killed right
    after ``hello``, and a state endpoint that publishes nothing; yields both endpoints."""
    from franka_bridge.protocol import PROTOCOL_VERSION

    def hello_only(request: Request) -> Reply | None:
        if request.command is not Command.HELLO:
            return None
        return Reply(request.request_id, ErrorCode.OK, "", hello_data(PROTOCOL_VERSION))

    with answering(hello_only) as (endpoint, context):
        silent = context.socket(zmq.PUB)
        silent.setsockopt(zmq.LINGER, 0)
        state_endpoint = f"tcp://127.0.0.1:{silent.bind_to_random_port('tcp://127.0.0.1')}"  # not port + 1: that may be taken
        try:
            yield endpoint, state_endpoint
        finally:
            silent.close()


def test_a_driver_whose_bridge_went_silent_names_the_lost_request_not_a_state_read(bridge_that_stops_answering):
    """After a request ran out of retries, a command says so before it reads the state stream
    (which may or may not still hold a message from the dead bridge)."""
    import numpy as np

    from rtgrasp_robot.drivers.bridge.bridge_driver import BridgeDriver
    from rtgrasp_robot.planning.trajectory import plan_joint_motion
    from rtgrasp_robot.robot.limits import FR3_LIMITS

    endpoint, state_endpoint = bridge_that_stops_answering
    driver = BridgeDriver(endpoint, state_endpoint=state_endpoint, timeout_s=0.1, retries=1)
    driver.connect()
    try:
        with pytest.raises(BridgeConnectionError, match="unanswered after 1 attempts"):
            driver.client.call(Command.HEARTBEAT)
        with pytest.raises(BridgeConnectionError, match="an earlier request got no reply"):
            driver.gripper_move(0.04, 0.05)
        q0 = np.zeros(7)
        with pytest.raises(BridgeConnectionError, match="an earlier request got no reply"):
            driver.execute(plan_joint_motion(q0, q0 + 0.05, FR3_LIMITS.scaled(0.2)))
    finally:
        driver.disconnect()


STATE_READERS = """
import threading

import numpy as np
from franka_bridge.messages import State
from franka_bridge.protocol import encode_state

from rtgrasp_robot.drivers.bridge.client import StateSubscriber
from tests.drivers.fake_bridge import publishing

q = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
frame = encode_state(State(5.0, q, [0.0] * 7, q, np.eye(4).ravel().tolist(), 0.08, "Idle", None, "", False, 0.0))
with publishing(frame, "tcp://127.0.0.1:*") as endpoint:
    subscriber = StateSubscriber(endpoint)
    errors = []

    def read() -> None:
        try:
            for _ in range(40):
                subscriber.latest(5.0)
        except Exception as error:
            errors.append(error)

    readers = [threading.Thread(target=read) for _ in range(4)]
    for reader in readers:
        reader.start()
    for reader in readers:
        reader.join()
    subscriber.close()
    print(errors or "ok")
"""


def test_the_state_stream_may_be_read_from_several_threads_at_once() -> None:
    """A motion's settle reads the state on the executing thread while another thread (a test, the
    trial's logger) reads it too; one ZeroMQ socket polled from two threads at once aborted the
    process (``Fatal Python error: Aborted`` in a CI run), so the reads take turns. In a child
    process, which such an abort would end."""
    result = run_child([sys.executable, "-c", STATE_READERS], cwd=REPO)
    assert result.returncode == 0 and result.stdout.strip() == "ok", (result.returncode, result.stdout, result.stderr[-2000:])
