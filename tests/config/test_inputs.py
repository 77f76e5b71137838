"""Reading a user's file, image, point cloud or CurveZMQ key: a bad one is a ConfigError naming the
file and what is wrong, and a FIFO is refused without being opened (issue 28)."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import cv2
import numpy as np
import pytest

from rtgrasp_robot.config.inputs import read_curve_key, read_image, read_number_table, read_text, regular_file
from rtgrasp_robot.errors import ConfigError
from tests.conftest import guard_s


@pytest.fixture
def fifo(tmp_path: Path) -> Path:
    path = tmp_path / "pipe.yaml"
    os.mkfifo(path)
    return path


def refused_without_blocking(call, *args, **kwargs) -> ConfigError:
    """Run ``call`` in a thread; it must raise a ConfigError, and must not block on a FIFO."""
    caught: list[BaseException] = []
    done = threading.Event()

    def run() -> None:
        try:
            call(*args, **kwargs)
        except BaseException as err:  # noqa: BLE001 - handed to the test
            caught.append(err)
        done.set()

    threading.Thread(target=run, daemon=True).start()
    assert done.wait(guard_s(60.0)), "the call blocked"
    assert caught and isinstance(caught[0], ConfigError), caught
    return caught[0]


def test_a_fifo_is_refused_without_being_opened(fifo: Path) -> None:
    err = refused_without_blocking(read_text, fifo, "workcell file")
    assert "is a FIFO (named pipe)" in err.problem and err.source == str(fifo)


@pytest.mark.parametrize(
    ("make", "words"),
    [
        (lambda p: None, "does not exist"),
        (lambda p: p.mkdir(), "is a folder"),
    ],
)
def test_a_missing_file_or_a_folder_is_named(tmp_path: Path, make, words: str) -> None:
    path = tmp_path / "thing"
    make(path)
    with pytest.raises(ConfigError, match=words):
        regular_file(path, "object file")


def test_binary_bytes_are_not_text(tmp_path: Path) -> None:
    (tmp_path / "z.txt").write_bytes(b"\x89PNG\r\n\x1a\n\xff")
    with pytest.raises(ConfigError, match=r"is not UTF-8 text \(byte 0x89 at offset 0\)"):
        read_text(tmp_path / "z.txt", "z.txt")


@pytest.mark.parametrize(
    ("content", "words"),
    [
        (b"", "is empty (0 bytes)"),
        (b"not an image at all", "cannot be decoded (19 bytes"),
        (b"\x89PNG\r\n\x1a\n" + b"\x00" * 40, "cannot be decoded"),
    ],
)
def test_a_bad_image_is_a_config_error(tmp_path: Path, content: bytes, words: str) -> None:
    path = tmp_path / "pcd0100r.png"
    path.write_bytes(content)
    with pytest.raises(ConfigError, match=words.replace("(", r"\(").replace(")", r"\)")):
        read_image(path, what="Cornell image")


def test_a_good_image_reads_as_cv2_would(tmp_path: Path) -> None:
    image = np.random.default_rng(0).integers(0, 255, (8, 9, 3), dtype=np.uint8)
    cv2.imwrite(str(tmp_path / "a.png"), image)
    assert np.array_equal(read_image(tmp_path / "a.png"), image)


@pytest.mark.parametrize(
    ("text", "key", "words"),
    [
        ("1 2 3 4 5\n1 2 x 4 5\n", "line 2", "holds text where numbers belong"),
        ("1 2 3\n", "line 1", "needs at least 5 numbers a line, got 3"),
        ("1 2 3 4 5\n1 2 3 4 5 6\n", "line 2", "needs 5 numbers a line, got 6"),
    ],
)
def test_a_table_of_numbers_names_the_bad_line(text: str, key: str, words: str) -> None:
    with pytest.raises(ConfigError, match=words) as caught:
        read_number_table(text, "pcd0100.txt", min_columns=5)
    assert caught.value.key == key


def test_a_table_of_numbers_reads() -> None:
    assert read_number_table("1 2 3 4 5\n\n6 7 8 9 10\n", "x", min_columns=5).shape == (2, 5)
    assert read_number_table("", "x", min_columns=5).shape == (0, 5)


@pytest.fixture
def key_pair(tmp_path: Path) -> tuple[Path, Path]:
    import zmq.auth

    public, secret = zmq.auth.create_certificates(str(tmp_path), "client")
    return Path(public), Path(secret)


def test_a_key_pair_reads(key_pair) -> None:
    public, secret = key_pair
    assert read_curve_key(public, secret=False)[1] is None
    public_key, secret_key = read_curve_key(secret, secret=True)
    assert len(public_key) == len(secret_key) == 40


@pytest.mark.parametrize(
    ("content", "words"),
    [
        (b"garbage\n", "is not a CurveZMQ key file"),
        (b"\xff\xfe\x00\x01", "is not UTF-8 text"),
        (b"", "is not a CurveZMQ key file"),
        (b'metadata\ncurve\n    public-key = "abc"\n', "its public key is not 40 Z85 characters"),
    ],
)
def test_a_bad_key_file_is_a_config_error(tmp_path: Path, content: bytes, words: str) -> None:
    (tmp_path / "bridge.key").write_bytes(content)
    with pytest.raises(ConfigError, match=words):
        read_curve_key(tmp_path / "bridge.key", secret=False, key="driver.server_public_key")


def test_a_public_key_where_the_secret_one_belongs_is_named(key_pair) -> None:
    with pytest.raises(ConfigError, match="holds no secret key; pass the .key_secret file"):
        read_curve_key(key_pair[0], secret=True)


def test_a_missing_key_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="the CurveZMQ key file does not exist"):
        read_curve_key(tmp_path / "none.key", secret=False)


def test_the_bridge_clients_keys_are_read_through_one_reader(key_pair, tmp_path: Path) -> None:
    from rtgrasp_robot.drivers.bridge.client import CurveKeys

    (tmp_path / "bridge.key").write_bytes(b"\x00\x01garbage")
    with pytest.raises(ConfigError) as caught:
        CurveKeys(tmp_path / "bridge.key", key_pair[1])
    assert caught.value.key == "driver.server_public_key"
    with pytest.raises(ConfigError, match="holds no secret key") as caught:
        CurveKeys(key_pair[0], key_pair[0])
    assert caught.value.key == "driver.client_secret_key"
    keys = CurveKeys(key_pair[0], key_pair[1])
    assert keys.secret_key is not None and len(keys.server_public_key) == 40
