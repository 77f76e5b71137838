"""The bridge client against faulty bridges on real loopback sockets: each fault is named, and
the link counts as lost from the first bad answer on (no simulator needed)."""

from __future__ import annotations

import threading

import pytest
from franka_bridge.protocol import PROTOCOL_VERSION, Command, ErrorCode, Reply, decode_request, encode_reply

from rtgrasp_robot.drivers.bridge.bridge_driver import BridgeDriver
from rtgrasp_robot.drivers.bridge.client import BridgeClient, StateSubscriber
from rtgrasp_robot.errors import BridgeConnectionError, BridgeReplyError, BridgeVersionError, ConnectionLostError
from tests.conftest import guard_s
from tests.drivers.fake_bridge import EXPECTED_MESSAGE, FAULTY_ANSWERS, FAULTY_STATES, answering_frames, hello_data, publishing

NO_MOTION = {"motion": None, "was_moving": False}


class TurningBridge:
    """Answers like a healthy bridge at rest until :attr:`faulty` is set, then with that faulty
    answer; counts the requests it got."""

    def __init__(self) -> None:
        self.faulty = None
        self.requests = 0
        self.lock = threading.Lock()

    def __call__(self, frame: bytes) -> bytes:
        with self.lock:
            self.requests += 1
        if self.faulty is not None:
            return self.faulty(frame)
        request = decode_request(frame)
        data = hello_data() if request.command is Command.HELLO else NO_MOTION
        return encode_reply(Reply(request.request_id, ErrorCode.OK, "", data))


@pytest.mark.parametrize("fault", sorted(FAULTY_ANSWERS))
def test_a_faulty_bridge_at_connect_is_named_in_one_line(fault):
    with answering_frames(FAULTY_ANSWERS[fault]) as (endpoint, _):
        driver = BridgeDriver(endpoint, timeout_s=2.0, retries=1)
        with pytest.raises(BridgeReplyError) as caught:
            driver.connect()
    message = str(caught.value)
    assert EXPECTED_MESSAGE[fault].format(command="hello") in message and endpoint in message, message
    assert "\n" not in message
    assert isinstance(caught.value, ConnectionLostError), "the session stops: the arm's link cannot be trusted"
    assert isinstance(caught.value, BridgeVersionError) == (fault == "old-version")
    if fault == "old-version":
        assert (caught.value.bridge_version, caught.value.client_version) == (PROTOCOL_VERSION - 1, PROTOCOL_VERSION)


@pytest.mark.parametrize("fault", sorted(FAULTY_ANSWERS))
def test_a_bridge_that_turns_faulty_mid_session_loses_the_link_for_good(fault):
    bridge = TurningBridge()
    with answering_frames(bridge) as (endpoint, _):
        client = BridgeClient(endpoint, timeout_s=2.0, retries=2)
        client.open()
        assert client.hello()["protocol_version"] == PROTOCOL_VERSION
        assert client.call(Command.HEARTBEAT) == NO_MOTION
        bridge.faulty = FAULTY_ANSWERS[fault]
        with pytest.raises(BridgeReplyError, match=EXPECTED_MESSAGE[fault].format(command="heartbeat")) as first:
            client.call(Command.HEARTBEAT)
        assert client.lost and client.rebuilds == 0, "a bad answer is not retried: whatever sent it is not to be trusted"
        sent = bridge.requests
        with pytest.raises(BridgeReplyError) as later:
            client.call(Command.STOP)
        assert later.value is first.value, "every later call names the first bad answer"
        assert bridge.requests == sent, "nothing more goes out on a lost link"
        client.close()


def test_a_reply_to_another_request_is_not_a_valid_reply():
    def other_id(frame: bytes) -> bytes:
        return encode_reply(Reply("someone-else", ErrorCode.OK, "", NO_MOTION))

    with answering_frames(other_id) as (endpoint, _):
        client = BridgeClient(endpoint, timeout_s=2.0, retries=1)
        client.open()
        with pytest.raises(BridgeReplyError, match="it answered request 'someone-else' to request"):
            client.call(Command.HEARTBEAT)
        client.close()


def test_a_bridge_that_stops_answering_is_named_as_stopped_and_one_never_heard_as_absent():
    bridge = TurningBridge()
    with answering_frames(lambda frame: bridge(frame) if bridge.requests < 1 else None) as (endpoint, _):
        client = BridgeClient(endpoint, timeout_s=0.2, retries=2)
        client.open()
        client.hello()
        with pytest.raises(BridgeConnectionError) as caught:
            client.call(Command.HEARTBEAT)
        assert not isinstance(caught.value, BridgeReplyError)
        assert (
            f"lost the franka bridge at {endpoint}: it stopped answering within 0.4 s (heartbeat unanswered after 2 attempts of 0.2 s; its process stopped or killed"
            in str(caught.value)
        )
        client.close()
        never = BridgeClient(endpoint, timeout_s=0.2, retries=1)
        never.open()
        with pytest.raises(BridgeConnectionError, match=r"hello unanswered after 1 attempts of 0.2 s \(is it running at this address\?\)"):
            never.hello()
        never.close()


@pytest.mark.parametrize("fault", sorted(FAULTY_STATES))
def test_a_faulty_state_stream_is_named(fault):
    with publishing(FAULTY_STATES[fault], "tcp://127.0.0.1:*") as endpoint:
        subscriber = StateSubscriber(endpoint)
        try:
            with pytest.raises(BridgeReplyError) as caught:
                subscriber.latest(timeout_s=guard_s(10.0))  # a hang guard: the stream sends every 10 ms
        finally:
            subscriber.close()
    expected = "a state message that does not fit the protocol" if fault == "wrong-result" else EXPECTED_MESSAGE[fault]
    assert expected in str(caught.value) and endpoint in str(caught.value), str(caught.value)


def test_the_delay_proxy_forwards_every_message_whole_and_in_order():
    import zmq

    from tests.drivers.delay_proxy import DelayProxy

    payloads = [bytes([k]) * size for k, size in enumerate((1, 1000, 1 << 20, 3))]
    with answering_frames(lambda frame: frame[::-1]) as (endpoint, context), DelayProxy(endpoint, 0.01) as proxy:
        req = context.socket(zmq.REQ)
        req.setsockopt(zmq.LINGER, 0)
        req.connect(proxy.endpoint)
        try:
            for payload in payloads:
                req.send(payload + b"!")
                assert req.poll(int(guard_s(10.0) * 1000)), "a hang guard"
                assert req.recv() == b"!" + payload[::-1]
        finally:
            req.close()
        assert proxy.chunks >= 2 * len(payloads)
