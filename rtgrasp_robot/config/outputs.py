"""Checks on what a command will write (its ``--out``), made before any work starts.

A command that would fail to write its result only after minutes of work (or after querying a
server), or that would silently replace a reviewed file, fails here at once instead, with a
:class:`~rtgrasp_robot.errors.ConfigError` that names the option and what to do.
"""

from __future__ import annotations

import os
from pathlib import Path

from rtgrasp_robot.errors import ConfigError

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


def check_output_file(path: Path, *, option: str = "--out", force: bool | None = False) -> Path:
    """Check that ``path`` can be written as a new file.

    Args:
        path: The file the command will write.
        option: The command-line option that named it, for the message.
        force: Whether replacing an existing file was asked for (``--force``); ``None`` where
            the command has no ``--force`` and replacing is its documented behaviour.

    Returns:
        ``path``.

    Raises:
        ConfigError: ``path`` is a folder, exists (without ``force``), or its folder is
            missing, not a folder or not writable.
    """
    path = Path(path)
    if path.is_dir():
        raise ConfigError(SOURCE, option, f"'{path}' is a folder; give the path of a file to write")
    if path.exists() and force is False:
        raise ConfigError(SOURCE, option, f"'{path}' exists; pass --force to replace it, or choose another path")
    parent = path.absolute().parent
    if not parent.exists():
        raise ConfigError(SOURCE, option, f"the folder '{parent}' does not exist; create it first, or choose another path")
    _check_writable_folder(parent, option, f"cannot write '{path}'")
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
