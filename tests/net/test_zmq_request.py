"""``request_reply``: a ZeroMQ request and its reply within one deadline, on real sockets on 127.0.0.1."""

from __future__ import annotations

import threading
from collections.abc import Iterator

import pytest
import zmq

from rtgrasp_robot.net.zmq_request import request_reply
from tests.conftest import guard_s


@pytest.fixture
def context() -> Iterator[zmq.Context]:
    context = zmq.Context()
    yield context
    context.destroy(linger=0)


def _rep(context: zmq.Context) -> tuple[zmq.Socket, str]:
    rep = context.socket(zmq.REP)
    rep.setsockopt(zmq.LINGER, 0)
    rep.bind("tcp://127.0.0.1:*")
    return rep, rep.getsockopt_string(zmq.LAST_ENDPOINT)


def _req(context: zmq.Context, endpoint: str | None) -> zmq.Socket:
    req = context.socket(zmq.REQ)
    req.setsockopt(zmq.LINGER, 0)
    if endpoint is not None:
        req.connect(endpoint)
    return req


def test_a_reply_comes_back(context) -> None:
    rep, endpoint = _rep(context)
    answered = threading.Event()

    def echo() -> None:
        if rep.poll(int(guard_s(10.0) * 1000)):
            rep.send(b"re: " + rep.recv())
            answered.set()

    thread = threading.Thread(target=echo, daemon=True)
    thread.start()
    assert request_reply(_req(context, endpoint), b"hello", guard_s(10.0)) == b"re: hello"
    assert answered.wait(guard_s(10.0))
    thread.join(guard_s(10.0))


def test_a_request_with_no_peer_to_go_to_gives_up_instead_of_blocking(context) -> None:
    """A plain ``send`` on a REQ socket with no peer blocks forever; here the deadline ends it."""
    lonely = _req(context, None)
    assert request_reply(lonely, b"hello", 0.05) is None


def test_a_peer_that_never_answers_gives_none(context) -> None:
    rep, endpoint = _rep(context)
    assert request_reply(_req(context, endpoint), b"hello", 0.05) is None
    assert rep.poll(int(guard_s(10.0) * 1000)), "the request went out; only the reply was missing"
    assert rep.recv() == b"hello"
