"""Reading the files a user names: one way for each kind, each turning a bad file into a ConfigError.

A missing file, a folder or FIFO where a file belongs, an empty file, text that is not UTF-8, an
image no decoder reads, a table of numbers with text or too few columns, or a CurveZMQ key file
without its key all raise :class:`~rtgrasp_robot.errors.ConfigError` naming the file, what is
wrong and what to do; nothing blocks on a FIFO without a writer (only regular files are opened).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Any

import numpy as np

from rtgrasp_robot.errors import ConfigError

Z85_KEY_CHARS = 40
"""Length of a CurveZMQ key written in Z85, as ``zmq.auth`` key files hold it (32 bytes)."""


def regular_file(path: Path | str, what: str = "file", *, key: str = "") -> Path:
    """``path``, once it is known to be a regular file (never opened, so a FIFO cannot block).

    Args:
        path: The file.
        what: What the file is, for the message (``"object file"``).
        key: The option or key that named it.

    Returns:
        ``path`` as a :class:`Path`.

    Raises:
        ConfigError: It does not exist, cannot be looked at, or is a folder, FIFO, socket or device.
    """
    path = Path(path)
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise ConfigError(str(path), key, f"the {what} does not exist; check the path") from None
    except OSError as err:
        raise ConfigError(str(path), key, f"the {what} cannot be read: {err.strerror}") from None
    if stat.S_ISDIR(mode):
        raise ConfigError(str(path), key, f"is a folder; give the path of the {what}")
    if not stat.S_ISREG(mode):
        kind = "a FIFO (named pipe)" if stat.S_ISFIFO(mode) else "not a regular file"
        raise ConfigError(str(path), key, f"is {kind}; give the {what} itself (save a stream to a file first)")
    return path


PIPE_TIMEOUT_S = 30.0
"""How long a pipe (``<(cat file)``) may take to give all its bytes before it is refused [s]."""


def _read_pipe(path: Path, what: str, key: str, timeout_s: float) -> bytes:
    """A pipe's bytes up to its end, without ever blocking: opened non-blocking, so a FIFO with no
    writer reads as empty at once, and read against a deadline."""
    import select
    import time

    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as err:
        raise ConfigError(str(path), key, f"the {what} cannot be read: {err.strerror}") from None
    chunks: list[bytes] = []
    deadline = time.monotonic() + timeout_s
    try:
        while True:
            try:
                chunk = os.read(fd, 1 << 16)  # no writer (a bare FIFO): the end, at once
            except BlockingIOError:  # a writer that has not written yet
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise ConfigError(
                        str(path), key, f"the {what} is a pipe that gave no end of data within {timeout_s:.0f} s; save it to a file first"
                    ) from None
                select.select([fd], [], [], remaining)
                continue
            if not chunk:
                return b"".join(chunks)
            chunks.append(chunk)
    finally:
        os.close(fd)


def read_bytes(
    path: Path | str,
    what: str = "file",
    *,
    key: str = "",
    allow_empty: bool = True,
    pipes: bool = False,
    pipe_timeout_s: float = PIPE_TIMEOUT_S,
) -> bytes:
    """The bytes of a regular file (or, with ``pipes``, of a pipe such as ``<(cat file)``, read
    once, non-blocking and against a deadline: a FIFO with no writer reads as empty at once).

    Raises:
        ConfigError: See :func:`regular_file`; also an unreadable file, a pipe that does not end
            within ``pipe_timeout_s``, or an empty one where ``allow_empty`` is false.
    """
    path = Path(path)
    try:
        is_pipe = pipes and stat.S_ISFIFO(os.stat(path).st_mode)
    except OSError:
        is_pipe = False
    if is_pipe:
        data = _read_pipe(path, what, key, pipe_timeout_s)
        if not data:
            raise ConfigError(str(path), key, f"the {what} is a pipe that gave no data (a FIFO with no writer?); give the file itself")
        return data
    path = regular_file(path, what, key=key)
    try:
        data = path.read_bytes()
    except OSError as err:
        raise ConfigError(str(path), key, f"the {what} cannot be read: {err.strerror}") from None
    if not data and not allow_empty:
        raise ConfigError(str(path), key, f"the {what} is empty (0 bytes); write it again")
    return data


def read_text(path: Path | str, what: str = "file", *, key: str = "") -> str:
    """The UTF-8 text of a regular file.

    Raises:
        ConfigError: See :func:`read_bytes`; also bytes that are not UTF-8 (a binary file).
    """
    data = read_bytes(path, what, key=key)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(
            str(path), key, f"is not UTF-8 text (byte {data[err.start]:#04x} at offset {err.start}); is it the {what}?"
        ) from None


def read_image(path: Path | str, flags: int | None = None, what: str = "image", *, key: str = "") -> np.ndarray:
    """An image file decoded by OpenCV (BGR for colour, as ``cv2.imread`` gives it).

    Args:
        path: A PNG, JPEG, ... file.
        flags: ``cv2.IMREAD_*`` (default: ``IMREAD_COLOR``).
        what: What the image is, for the message.
        key: The option or key that named it.

    Raises:
        ConfigError: See :func:`read_bytes`; also an empty file or one no decoder reads.
    """
    import cv2

    data = read_bytes(path, what, key=key, allow_empty=False)
    try:
        image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR if flags is None else flags)
    except cv2.error:
        image = None
    if image is None or image.size == 0:
        raise ConfigError(
            str(path), key, f"the {what} cannot be decoded ({len(data)} bytes that are no PNG, JPEG or other image); replace it"
        )
    return image


def read_number_table(text: str, source: str, *, min_columns: int, first_line: int = 1, what: str = "table") -> np.ndarray:
    """Rows of whitespace-separated numbers, as a float array of shape (rows, columns).

    Args:
        text: The rows.
        source: The file, for the message.
        min_columns: The fewest numbers a row holds.
        first_line: The file's line number of the first row, for the message.
        what: What the table is, for the message.

    Raises:
        ConfigError: A row holds text or fewer than ``min_columns`` numbers, or rows differ in length.
    """
    rows: list[list[float]] = []
    for number, line in enumerate(text.splitlines(), start=first_line):
        parts = line.split()
        if not parts:
            continue
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise ConfigError(source, f"line {number}", f"the {what} holds text where numbers belong: {line[:60]!r}") from None
        if len(values) < min_columns or (rows and len(values) != len(rows[0])):
            expected = len(rows[0]) if rows else f"at least {min_columns}"
            raise ConfigError(source, f"line {number}", f"the {what} needs {expected} numbers a line, got {len(values)}: {line[:60]!r}")
        rows.append(values)
    return np.array(rows, dtype=np.float64).reshape(len(rows), len(rows[0]) if rows else min_columns)


def read_curve_key(path: Path | str, *, secret: bool, key: str = "") -> tuple[bytes, bytes | None]:
    """A CurveZMQ key file, as ``zmq.auth`` writes it (``*.key`` or ``*.key_secret``).

    Args:
        path: The key file.
        secret: The secret key is needed (a ``.key_secret`` file).
        key: The option or key that named it.

    Returns:
        The public key and the secret key (``None`` where the file holds none), both Z85.

    Raises:
        ConfigError: The file is missing, not a key file, holds a key of the wrong length, or
            lacks the secret key where one is needed.
    """
    import zmq
    import zmq.auth

    text = read_text(path, "CurveZMQ key file", key=key)
    hint = "make a key pair with zmq.auth.create_certificates (see drivers/franka_bridge/PROTOCOL.md)"
    try:
        public, secret_key = zmq.auth.load_certificate(str(path))
    except (ValueError, OSError, zmq.ZMQError) as err:
        raise ConfigError(str(path), key, f"is not a CurveZMQ key file ({err}); {hint}") from None
    if not text.strip() or public is None:
        raise ConfigError(str(path), key, f"holds no public key; {hint}")
    for name, value in (("public", public), ("secret", secret_key)):
        if value is not None and not _is_z85_key(value):
            raise ConfigError(str(path), key, f"its {name} key is not {Z85_KEY_CHARS} Z85 characters; {hint}")
    if secret and secret_key is None:
        raise ConfigError(str(path), key, "holds no secret key; pass the .key_secret file")
    return public, secret_key


def _is_z85_key(value: Any) -> bool:
    import zmq.utils.z85

    if not isinstance(value, bytes) or len(value) != Z85_KEY_CHARS:
        return False
    try:
        zmq.utils.z85.decode(value)
    except (ValueError, KeyError, TypeError, IndexError):
        return False
    return True
