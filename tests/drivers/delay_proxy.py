"""A TCP proxy on 127.0.0.1 that delays every chunk it forwards: a slow network between the
application's ZeroMQ sockets and the bridge, for tests and benchmarks.

Each accepted connection gets its own connection to the upstream address; in each direction, a
reader thread stamps every chunk it receives with the time it is due (received + ``delay_s``)
and a writer thread sends the chunks in order, each no earlier than its due time. So every
message arrives ``delay_s`` late, and the link's throughput stays what it was.
"""

from __future__ import annotations

import queue
import socket
import threading
import time
from types import TracebackType
from typing import Self

CHUNK_BYTES = 1 << 16
ACCEPT_POLL_S = 0.05
"""How often the listener checks whether it should stop [s]."""


def _host_port(endpoint: str) -> tuple[str, int]:
    """``tcp://HOST:PORT`` to ``(HOST, PORT)``.

    Raises:
        ValueError: Not a ``tcp://`` endpoint with a numeric port.
    """
    if not endpoint.startswith("tcp://"):
        raise ValueError(f"the delay proxy forwards TCP only, not {endpoint!r}")
    host, _, port = endpoint[len("tcp://") :].rpartition(":")
    if not port.isdigit():
        raise ValueError(f"{endpoint!r} has no numeric port")
    return host, int(port)


class DelayProxy:
    """Forwards ``tcp://127.0.0.1:<its port>`` to ``upstream``, ``delay_s`` late each way.

    Args:
        upstream: Where to forward, ``tcp://HOST:PORT``.
        delay_s: How late each chunk arrives, in each direction [s].

    Attributes:
        endpoint: Where it listens (after :meth:`start`), ``tcp://127.0.0.1:PORT``.
        chunks: How many chunks it has forwarded, both directions together.
    """

    def __init__(self, upstream: str, delay_s: float) -> None:
        if not delay_s >= 0:
            raise ValueError(f"delay_s must be at least 0, got {delay_s}")
        self.upstream = _host_port(upstream)
        self.delay_s = delay_s
        self.endpoint = ""
        self.chunks = 0
        self._listener: socket.socket | None = None
        self._stop = threading.Event()
        self._sockets: list[socket.socket] = []
        self._threads: list[threading.Thread] = []
        self._lock = threading.Lock()

    def start(self) -> DelayProxy:
        """Listen on a port the system picks; returns ``self``."""
        listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        listener.bind(("127.0.0.1", 0))
        listener.listen()
        listener.settimeout(ACCEPT_POLL_S)
        self._listener = listener
        self.endpoint = f"tcp://127.0.0.1:{listener.getsockname()[1]}"
        self._spawn(self._accept_loop, "accept")
        return self

    def close(self) -> None:
        """Stop listening and drop every connection."""
        self._stop.set()
        with self._lock:
            sockets = [s for s in (self._listener, *self._sockets) if s is not None]
        for sock in sockets:
            try:
                sock.close()
            except OSError:
                pass
        for thread in list(self._threads):
            thread.join(timeout=2.0)

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None) -> None:
        self.close()

    # ------------------------------------------------------------------ threads
    def _spawn(self, target, name: str, *args) -> None:
        thread = threading.Thread(target=target, args=args, name=f"delay-proxy-{name}", daemon=True)
        thread.start()
        with self._lock:
            self._threads.append(thread)

    def _accept_loop(self) -> None:
        while not self._stop.is_set():
            try:
                client, _ = self._listener.accept()
            except TimeoutError:
                continue
            except OSError:  # closed
                return
            try:
                server = socket.create_connection(self.upstream, timeout=5.0)
            except OSError:
                client.close()  # nobody upstream: the client sees a refused connection, as without the proxy
                continue
            for sock in (client, server):
                sock.settimeout(None)
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            with self._lock:
                self._sockets += [client, server]
            for source, sink, name in ((client, server, "up"), (server, client, "down")):
                chunks: queue.Queue[tuple[float, bytes]] = queue.Queue()
                self._spawn(self._read, f"{name}-read", source, chunks)
                self._spawn(self._write, f"{name}-write", sink, chunks)

    def _read(self, source: socket.socket, chunks: queue.Queue) -> None:
        """Stamp each chunk with its due time; an empty chunk marks the end."""
        while True:
            try:
                data = source.recv(CHUNK_BYTES)
            except OSError:
                data = b""
            chunks.put((time.monotonic() + self.delay_s, data))
            if not data:
                return

    def _write(self, sink: socket.socket, chunks: queue.Queue) -> None:
        """Send each chunk at its due time, in order; end the direction at the end mark."""
        while True:
            due_s, data = chunks.get()
            wait_s = due_s - time.monotonic()
            if wait_s > 0:
                time.sleep(wait_s)  # the delay this proxy is for
            try:
                if not data:
                    sink.shutdown(socket.SHUT_WR)
                    return
                sink.sendall(data)
            except OSError:
                return
            with self._lock:
                self.chunks += 1
