"""The bridge client's REQ socket after an interrupted request (no simulator needed)."""

from __future__ import annotations

import socket
import threading

import pytest
import zmq
from franka_bridge.protocol import Command, ErrorCode, Reply, decode_request, encode_reply

from rtgrasp_robot.drivers.bridge.client import BridgeClient


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture
def bridge_stand_in():
    """A REP socket that answers every request with an empty OK, on a real loopback port."""
    context = zmq.Context()
    rep = context.socket(zmq.REP)
    rep.setsockopt(zmq.LINGER, 0)
    port = _free_port()
    rep.bind(f"tcp://127.0.0.1:{port}")
    stop = threading.Event()

    def serve() -> None:
        while not stop.is_set():
            if rep.poll(50):
                request = decode_request(rep.recv())
                rep.send(encode_reply(Reply(request.request_id, ErrorCode.OK, "", {"motion": None})))

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{port}"
    stop.set()
    thread.join(timeout=2)
    rep.close()
    context.term()


def test_a_request_interrupted_by_ctrl_c_leaves_a_socket_that_can_send_the_stop(bridge_stand_in, monkeypatch):
    client = BridgeClient(bridge_stand_in, timeout_s=1.0, retries=2)
    client.open()
    assert client.call(Command.HEARTBEAT) == {"motion": None}
    original_poll = zmq.Socket.poll

    def interrupted(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(zmq.Socket, "poll", interrupted)
    with pytest.raises(KeyboardInterrupt):
        client.call(Command.HEARTBEAT)
    monkeypatch.setattr(zmq.Socket, "poll", original_poll)
    assert client.call(Command.STOP) == {"motion": None}, "the stop after Ctrl-C goes through"
    assert client.rebuilds == 1
    client.close()
