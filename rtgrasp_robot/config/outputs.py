"""Checks on what a command will write (its ``--out``), made before any work starts, and the
atomic writes every output goes through (:func:`atomic_file`, :func:`atomic_folder`).

A command that would fail to write its result only after minutes of work (or after querying a
server), or that would silently replace a reviewed file, fails here at once instead, with a
:class:`~rtgrasp_robot.errors.ConfigError` that names the option and what to do.
"""

from __future__ import annotations

import contextlib
import errno
import glob
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from rtgrasp_robot.errors import ConfigError, OutputWriteError

SOURCE = "<command line>"


def _nearest_existing(path: Path) -> Path:
    """``path``, or the closest folder above it that exists."""
    path = path.absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _check_writable_folder(folder: Path, option: str, what: str) -> None:
    if not folder.is_dir():
        raise ConfigError(SOURCE, option, f"{what}: '{folder}' is a file, not a folder; choose another path")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ConfigError(SOURCE, option, f"{what}: the folder '{folder}' is not writable; choose another path")


def check_output_file(path: Path, *, option: str = "--out", force: bool | None = False, parents: bool = False) -> Path:
    """Check that ``path`` can be written as a new file.

    Args:
        path: The file the command will write.
        option: The command-line option that named it, for the message.
        force: Whether replacing an existing file was asked for (``--force``); ``None`` where
            the command has no ``--force`` and replacing is its documented behaviour.
        parents: The command makes missing folders above the file.

    Returns:
        ``path``.

    Raises:
        ConfigError: ``path`` is a folder, exists (without ``force``), or its folder is
            missing (without ``parents``), a file, or not writable.
    """
    path = Path(path)
    if path.is_dir():
        raise ConfigError(SOURCE, option, f"'{path}' is a folder; give the path of a file to write")
    if path.exists() and force is False:
        raise ConfigError(SOURCE, option, f"'{path}' exists; pass --force to replace it, or choose another path")
    parent = path.absolute().parent
    nearest = _nearest_existing(parent)
    if nearest.is_dir() and nearest != parent and not parents:
        raise ConfigError(SOURCE, option, f"the folder '{parent}' does not exist; create it first, or choose another path")
    _check_writable_folder(nearest, option, f"cannot write '{path}'")
    return path


def check_output_folder(path: Path, *, option: str = "--out", force: bool | None = False) -> Path:
    """Check that ``path`` can be made into (or is) a folder the command writes into.

    Args:
        path: The folder (created with its parents when it does not exist).
        option: The command-line option that named it, for the message.
        force: Whether writing into an existing folder that holds files was asked for
            (``--force``); ``None`` where the command reuses its folder by design.

    Returns:
        ``path``.

    Raises:
        ConfigError: ``path`` is a file, holds files (without ``force``), or the closest
            existing folder above it is a file or is not writable.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(SOURCE, option, f"'{path}' is a file, not a folder; choose another path")
    if path.is_dir() and force is False and any(path.iterdir()):
        raise ConfigError(SOURCE, option, f"the folder '{path}' is not empty; pass --force to write over it, or choose another path")
    _check_writable_folder(_nearest_existing(path), option, f"cannot make '{path}'")
    return path


# --------------------------------------------------------------------------- atomic outputs

_PARTIAL = ".partial-"


def _partial_name(path: Path, pid: int | None = None) -> Path:
    """A temporary sibling of ``path``: in the same folder, so the final rename stays on one
    filesystem, hidden, and with the same suffix, so writers that choose a format by it still do."""
    return path.with_name(f".{path.stem}{_PARTIAL}{os.getpid() if pid is None else pid}{path.suffix}")


_REASONS = {errno.ENOSPC: "no space left on the device", errno.EDQUOT: "the disk quota is exceeded"}
_WRITE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO)
"""Why a write fails for reasons of its place (full, read-only, forbidden, broken), not of the program."""


def _remove_stale_partials(path: Path) -> None:
    """Remove what a killed earlier run left beside ``path``: temporary outputs of processes that are gone."""
    parent = path.absolute().parent
    if not parent.is_dir():
        return
    prefix = f".{path.stem}{_PARTIAL}"
    for stale in parent.glob(f"{glob.escape(prefix)}*{glob.escape(path.suffix)}"):
        pid = stale.name[len(prefix) : len(stale.name) - len(path.suffix)]
        if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)) and stale == _partial_name(path, int(pid)):
            if stale.is_dir() and not stale.is_symlink():
                shutil.rmtree(stale, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    stale.unlink()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _write_failure(path: Path, err: BaseException) -> OutputWriteError | None:
    """The :class:`OutputWriteError` for a failed write, or ``None`` where ``err`` is no I/O failure.

    Libraries wrap a full disk in their own errors (safetensors' ``SafetensorError``, OpenCV's
    ``cv2.error``); those that say so are I/O failures too.
    """
    if isinstance(err, OutputWriteError):  # a file inside a folder being written: name the folder
        return OutputWriteError(str(path), err.reason)
    if isinstance(err, OSError) and (err.errno in _WRITE_ERRNOS or err.errno is None):
        reason = _REASONS.get(err.errno) if err.errno is not None else None
        return OutputWriteError(str(path), reason or err.strerror or str(err))
    text = str(err)
    for words, reason in (
        ("No space left", "no space left on the device"),
        ("Disk quota", "the disk quota is exceeded"),
        ("Permission denied", "permission denied"),
    ):
        if words in text:
            return OutputWriteError(str(path), reason)
    return None


@contextlib.contextmanager
def atomic_file(path: Path) -> Iterator[Path]:
    """Write a file under a temporary name in its folder; rename it to ``path`` when the block ends.

    A Ctrl-C, an error or a full disk inside the block leaves ``path`` as it was (absent, or the
    earlier file) and removes the temporary one.

    Args:
        path: The file to write.

    Yields:
        The temporary path to write to.

    Raises:
        OutputWriteError: The file could not be written (a full disk, no permission).
    """
    path = Path(path)
    partial = _partial_name(path)
    _remove_stale_partials(path)
    try:
        yield partial
        os.replace(partial, path)
    except BaseException as err:
        with contextlib.suppress(OSError):
            partial.unlink()
        failure = _write_failure(path, err) if isinstance(err, Exception) else None
        if failure is not None:
            raise failure from None
        raise


def write_text_atomic(path: Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through :func:`atomic_file`; returns ``path``."""
    with atomic_file(path) as partial:
        partial.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes_atomic(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through :func:`atomic_file`; returns ``path``."""
    with atomic_file(path) as partial:
        partial.write_bytes(data)
    return Path(path)


@contextlib.contextmanager
def atomic_folder(path: Path) -> Iterator[Path]:
    """Fill a folder under a temporary name beside it; put it in place of ``path`` when the block ends.

    An existing ``path`` (empty, or one the caller was allowed to replace) is swapped out and
    removed only after the new folder is in place. A Ctrl-C, an error or a full disk inside the
    block leaves ``path`` as it was and removes the temporary folder.

    Args:
        path: The folder to write.

    Yields:
        The temporary folder (created) to write into.

    Raises:
        OutputWriteError: The folder could not be written (a full disk, no permission).
    """
    path = Path(path)
    partial = _partial_name(path)
    _remove_stale_partials(path)
    try:
        path.absolute().parent.mkdir(parents=True, exist_ok=True)
        partial.mkdir()
        yield partial
        _swap_in(partial, path)
    except BaseException as err:
        shutil.rmtree(partial, ignore_errors=True)
        failure = _write_failure(path, err) if isinstance(err, Exception) else None
        if failure is not None:
            raise failure from None
        raise


def _swap_in(partial: Path, path: Path) -> None:
    """Rename ``partial`` to ``path``; an existing ``path`` is renamed aside first, then removed."""
    if not path.exists() and not path.is_symlink():
        os.rename(partial, path)
        return
    old = path.with_name(f".{path.name}.old-{os.getpid()}")
    os.rename(path, old)
    try:
        os.rename(partial, path)
    except BaseException:
        os.rename(old, path)
        raise
    if old.is_dir() and not old.is_symlink():
        shutil.rmtree(old)
    else:
        old.unlink()
