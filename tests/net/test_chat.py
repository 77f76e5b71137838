"""The chat client bounds each whole request, against real servers on 127.0.0.1 that misbehave."""

from __future__ import annotations

import json
import socket
import threading
import time

import pytest

from rtgrasp_robot.errors import ModelServerError
from rtgrasp_robot.net.chat import ChatClient
from tests.conftest import guard_s

DRIP_PERIOD_S = 0.05
DRIP_FOR_S = 60.0  # far beyond the test's own timeout: only the client's deadline ends a request
ANSWER = json.dumps({"choices": [{"message": {"role": "assistant", "content": "Grasp: [x=0.5, y=0.5, theta=0.0]"}}]}).encode()


class DripServer:
    """Accepts connections, reads the request, then sends ``head`` at once and drips ``tail``
    one byte per period until the client hangs up."""

    def __init__(self, head: bytes, tail: bytes) -> None:
        self.head, self.tail = head, tail
        self.connections = 0
        self.hung_up = threading.Event()
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.url = f"http://127.0.0.1:{self.listener.getsockname()[1]}"
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.listener.accept()
            except OSError:
                return
            self.connections += 1
            threading.Thread(target=self._drip, args=(conn,), daemon=True).start()

    def _drip(self, conn: socket.socket) -> None:
        with conn:
            conn.recv(65536)
            try:
                conn.sendall(self.head)
                end = time.monotonic() + DRIP_FOR_S
                for byte in self.tail:
                    if time.monotonic() > end:
                        return
                    conn.sendall(bytes([byte]))
                    time.sleep(DRIP_PERIOD_S)  # the drip is the behaviour under test
            except OSError:
                self.hung_up.set()

    def close(self) -> None:
        self.listener.close()


def headers(length: int) -> bytes:
    return f"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {length}\r\n\r\n".encode()


@pytest.mark.timeout(30)
@pytest.mark.parametrize(
    ("head", "tail"),
    [
        (b"", headers(len(ANSWER)) + ANSWER),  # the status line and headers drip
        (headers(len(ANSWER) * 1000), ANSWER * 1000),  # the body drips
    ],
    ids=["headers", "body"],
)
def test_a_server_that_drips_its_answer_times_out_as_a_whole_request(head: bytes, tail: bytes) -> None:
    server = DripServer(head, tail)
    try:
        client = ChatClient(server.url, timeout_s=0.5, retries=1, backoff_s=0.0)
        with pytest.raises(ModelServerError, match=r"timed out after 0.5 s, after 2 attempts"):
            client.complete({"messages": []})
        assert server.connections == 2
        assert server.hung_up.wait(guard_s(5.0)), "the client closed the dripping connection"
    finally:
        server.close()


def test_a_whole_answer_within_the_deadline_is_read() -> None:
    server = DripServer(headers(len(ANSWER)) + ANSWER, b"")
    try:
        assert ChatClient(server.url, timeout_s=guard_s(5.0), retries=0).complete({"messages": []}).startswith("Grasp:")
    finally:
        server.close()


@pytest.mark.parametrize("answer", [b"HTTP/1.1 200 OK\r\nContent-Length: 50\r\n\r\nshort", b"not http at all\r\n\r\n"])
def test_a_broken_answer_is_a_server_error_not_a_traceback(answer: bytes) -> None:
    server = DripServer(answer, b"")
    try:
        with pytest.raises(ModelServerError, match="model server"):
            ChatClient(server.url, timeout_s=guard_s(2.0), retries=0).complete({"messages": []})
    finally:
        server.close()


def test_only_http_urls_are_accepted() -> None:
    with pytest.raises(ValueError, match="http:// or https://"):
        ChatClient("ftp://x")
