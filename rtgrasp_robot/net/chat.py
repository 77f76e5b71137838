"""A small client for OpenAI-compatible ``/v1/chat/completions`` servers (vLLM, SGLang, ...).

Each request is bounded as a whole: ``timeout_s`` runs from the connection to the last byte of
the answer. A socket timeout alone bounds each read, so a server that drips its answer a byte
at a time would hold the client forever; here a watchdog shuts the connection's socket down
when the request's time is up, which ends any read in progress. Timeouts, refused connections,
broken answers and 5xx answers are retried a bounded number of times with exponential back-off;
anything else fails at once with a clear error.
"""

from __future__ import annotations

import functools
import http.client
import json
import socket
import threading
import time
import urllib.error
import urllib.request
from typing import Any

from rtgrasp_robot.errors import ModelServerError
from rtgrasp_robot.net.urls import url_problem
from rtgrasp_robot.stops import pause


class _Deadline:
    """The moment a request's time is up; shuts down the sockets it watches then."""

    def __init__(self, seconds: float) -> None:
        self.at = time.monotonic() + seconds
        self.expired = False
        self._timers: list[threading.Timer] = []

    def watch(self, sock: socket.socket) -> None:
        """Shut ``sock`` down at the deadline (the read blocked on it returns)."""
        timer = threading.Timer(max(0.0, self.at - time.monotonic()), self._expire, args=(sock,))
        timer.daemon = True
        self._timers.append(timer)
        timer.start()

    def _expire(self, sock: socket.socket) -> None:
        self.expired = True
        try:
            socket.socket.shutdown(sock, socket.SHUT_RDWR)  # the raw socket's, also under TLS
        except OSError:
            pass  # already closed

    def cancel(self) -> None:
        """Stop watching (the request is over)."""
        for timer in self._timers:
            timer.cancel()


class _DeadlineConnection:
    """Mixed into an HTTP(S) connection: its socket is watched by the request's deadline."""

    def __init__(self, *args: Any, deadline: _Deadline, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._deadline = deadline

    def connect(self) -> None:
        super().connect()  # type: ignore[misc]  # a mixin: connect() is the HTTP(S)Connection's it is mixed into
        self._deadline.watch(self.sock)  # type: ignore[attr-defined]  # that connection's socket, as above


class _DeadlineHTTPConnection(_DeadlineConnection, http.client.HTTPConnection):
    pass


class _DeadlineHTTPSConnection(_DeadlineConnection, http.client.HTTPSConnection):
    pass


class _DeadlineHTTPHandler(urllib.request.HTTPHandler):
    def __init__(self, deadline: _Deadline) -> None:
        super().__init__()
        self._deadline = deadline

    def http_open(self, req: urllib.request.Request) -> http.client.HTTPResponse:
        return self.do_open(functools.partial(_DeadlineHTTPConnection, deadline=self._deadline), req)


class _DeadlineHTTPSHandler(urllib.request.HTTPSHandler):
    def __init__(self, deadline: _Deadline) -> None:
        super().__init__()
        self._deadline = deadline

    def https_open(self, req: urllib.request.Request) -> http.client.HTTPResponse:
        # HTTPSHandler keeps its SSL context in the private _context, which typeshed does not declare.
        context = getattr(self, "_context", None)
        return self.do_open(functools.partial(_DeadlineHTTPSConnection, deadline=self._deadline), req, context=context)


class ChatClient:
    """Posts chat-completion requests.

    Args:
        url: The server's base URL; ``/v1/chat/completions`` is appended.
        timeout_s: Time allowed for one whole request, from connecting to the answer's last byte [s].
        retries: Further attempts after a timeout, a refused connection, a broken answer or a 5xx.
        backoff_s: Wait before the first retry, doubled each time [s].

    Raises:
        ValueError: ``url`` is not an http:// or https:// URL.
    """

    def __init__(self, url: str, *, timeout_s: float = 30.0, retries: int = 2, backoff_s: float = 0.5) -> None:
        problem = url_problem(url)
        if problem is not None:
            raise ValueError(f"the server's URL is unusable: {problem}")
        self.url = url
        self.endpoint = url.rstrip("/") + "/v1/chat/completions"
        self.timeout_s = timeout_s
        self.retries = retries
        self.backoff_s = backoff_s

    def post(self, payload: dict[str, Any]) -> dict[str, Any]:
        """Send one request; returns the decoded JSON answer.

        Raises:
            ModelServerError: Unreachable, too slow, failing (after the retries) or not JSON.
        """
        body = json.dumps(payload).encode("utf-8")
        delay = self.backoff_s
        last = "no attempt made"
        for attempt in range(self.retries + 1):
            if attempt:
                pause(delay)  # a stop request ends the back-off (rtgrasp_robot.stops)
                delay *= 2
            deadline = _Deadline(self.timeout_s)
            opener = urllib.request.build_opener(_DeadlineHTTPHandler(deadline), _DeadlineHTTPSHandler(deadline))
            request = urllib.request.Request(self.endpoint, data=body, headers={"Content-Type": "application/json"}, method="POST")
            timed_out = f"timed out after {self.timeout_s:g} s"
            try:
                with opener.open(request, timeout=self.timeout_s) as response:
                    raw = response.read()
            except urllib.error.HTTPError as err:
                last = f"HTTP {err.code} {err.reason}"
                if err.code >= 500:
                    continue
                raise ModelServerError(self.url, f"{last}: {_read_some(err)!r}") from None
            except (urllib.error.URLError, OSError, http.client.HTTPException) as err:
                reason = getattr(err, "reason", err)
                if (
                    deadline.expired
                    or isinstance(reason, (TimeoutError, socket.timeout))
                    or isinstance(err, (TimeoutError, socket.timeout))
                ):
                    last = timed_out
                elif isinstance(err, http.client.HTTPException):
                    last = f"a broken HTTP answer ({type(err).__name__})"
                else:
                    last = f"unreachable ({reason})"
                continue
            finally:
                deadline.cancel()
            try:
                return json.loads(raw)
            except (json.JSONDecodeError, UnicodeDecodeError):
                if deadline.expired:  # cut off by the deadline mid-answer
                    last = timed_out
                    continue
                raise ModelServerError(self.url, f"the answer is not JSON: {raw[:120]!r}") from None
        raise ModelServerError(self.url, f"{last}, after {self.retries + 1} attempts")

    def complete(self, payload: dict[str, Any]) -> str:
        """Send a request and return the first choice's message text.

        Raises:
            ModelServerError: As :meth:`post`, or the answer is not a chat completion.
        """
        reply = self.post(payload)
        try:
            text = reply["choices"][0]["message"]["content"]
        except (KeyError, IndexError, TypeError):
            raise ModelServerError(self.url, f"not a chat completion: {json.dumps(reply)[:160]}") from None
        if not isinstance(text, str):
            raise ModelServerError(self.url, "the completion's content is not text")
        return text


def _read_some(error: urllib.error.HTTPError) -> bytes:
    """The start of an error answer's body, or nothing when it cannot be read."""
    try:
        return error.read()[:200]
    except (OSError, http.client.HTTPException):
        return b""
