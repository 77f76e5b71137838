"""A small client for OpenAI-compatible ``/v1/chat/completions`` servers (vLLM, SGLang, ...).

Requests have a timeout and bounded retries with exponential back-off on timeouts, refused
connections and 5xx answers; anything else fails at once with a clear error.
"""

from __future__ import annotations

import json
import socket
import time
import urllib.error
import urllib.request
from typing import Any

from rtgrasp_robot.errors import ModelServerError


class ChatClient:
    """Posts chat-completion requests.

    Args:
        url: The server's base URL; ``/v1/chat/completions`` is appended.
        timeout_s: Time allowed for one request [s].
        retries: Further attempts after a timeout, a refused connection or a 5xx.
        backoff_s: Wait before the first retry, doubled each time [s].
    """

    def __init__(self, url: str, *, timeout_s: float = 30.0, retries: int = 2, backoff_s: float = 0.5) -> None:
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
                time.sleep(delay)
                delay *= 2
            request = urllib.request.Request(self.endpoint, data=body, headers={"Content-Type": "application/json"}, method="POST")
            try:
                with urllib.request.urlopen(request, timeout=self.timeout_s) as response:
                    raw = response.read()
            except urllib.error.HTTPError as err:
                last = f"HTTP {err.code} {err.reason}"
                if err.code >= 500:
                    continue
                raise ModelServerError(self.url, f"{last}: {err.read()[:200]!r}") from None
            except (urllib.error.URLError, TimeoutError, socket.timeout, ConnectionError) as err:
                reason = getattr(err, "reason", err)
                timed_out = isinstance(reason, (TimeoutError, socket.timeout)) or isinstance(err, (TimeoutError, socket.timeout))
                last = f"timed out after {self.timeout_s:g} s" if timed_out else f"unreachable ({reason})"
                continue
            try:
                return json.loads(raw)
            except (json.JSONDecodeError, UnicodeDecodeError):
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
