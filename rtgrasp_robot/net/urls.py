"""An OpenAI-compatible server's base URL, checked once, where it is given.

A URL that cannot be used (a port out of range, an unclosed IPv6 bracket, no host) is refused as
the option or the setting is read, naming what is wrong, instead of failing later as a refused
connection or a crashed trial.
"""

from __future__ import annotations

import re
from urllib.parse import urlsplit

SCHEMES = ("http", "https")
MAX_PORT = 65535
_BRACKETED = re.compile(r"^\[[0-9A-Fa-f:.]+(%[\w.-]+)?\](:\d*)?$")


def url_problem(url: str) -> str | None:
    """What makes ``url`` unusable as a server's base URL, or ``None`` when it is usable.

    Args:
        url: E.g. ``http://127.0.0.1:8000`` or ``https://[::1]:8443/api``.
    """
    try:
        parts = urlsplit(url)
    except ValueError as err:  # e.g. "Invalid IPv6 URL" for an unclosed bracket
        return f"{url!r} is not a URL ({err}); write an IPv6 host in brackets, e.g. http://[::1]:8000"
    if parts.scheme not in SCHEMES:
        return f"use an http:// or https:// URL, got {url!r}"
    host = parts.netloc.rpartition("@")[2]
    if ("[" in host or "]" in host) and not _BRACKETED.match(host):
        return f"{url!r} has a malformed IPv6 host; write it in brackets, then an optional port, e.g. http://[::1]:8000"
    try:
        port = parts.port
    except ValueError as err:
        return f"{url!r} has no usable port ({err}); give a port from 1 to {MAX_PORT}"
    if not parts.hostname:
        return f"{url!r} names no host, e.g. http://127.0.0.1:8000"
    if port == 0:
        return f"{url!r} has port 0; give a port from 1 to {MAX_PORT}"
    if parts.query or parts.fragment:
        return f"{url!r} has a query or fragment; give the server's base URL (/v1/chat/completions is appended)"
    return None


def is_server_url(url: str) -> bool:
    """Whether ``url`` is a usable server base URL (see :func:`url_problem`)."""
    return url_problem(url) is None


def server_url(text: str) -> str:
    """``argparse`` ``type=`` for a server URL option: the URL, or the reason it is refused.

    Raises:
        argparse.ArgumentTypeError: The URL is unusable (the command exits 2 with one line).
    """
    import argparse

    problem = url_problem(text)
    if problem is not None:
        raise argparse.ArgumentTypeError(problem)
    return text
