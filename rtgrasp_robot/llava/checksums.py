"""A model folder's file checksums, so a shipped model that is incomplete or damaged is refused.

``checksums.sha256`` lists every file of the folder in ``sha256sum``'s format (``sha256sum -c
checksums.sha256`` checks it by hand). :func:`verify_checksums` runs before a model loads: a file
that is missing or whose bytes changed names itself, instead of transformers quietly starting
the missing weights at random.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from rtgrasp_robot.errors import ModelLoadError

CHECKSUMS_FILE = "checksums.sha256"


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes, in hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_checksums(folder: Path) -> Path:
    """Write ``checksums.sha256`` for every file under ``folder`` (itself excluded).

    Returns:
        The checksums file.
    """
    folder = Path(folder)
    files = sorted(p for p in folder.rglob("*") if p.is_file() and p.name != CHECKSUMS_FILE)
    lines = [f"{file_sha256(p)}  {p.relative_to(folder).as_posix()}" for p in files]
    path = folder / CHECKSUMS_FILE
    path.write_text("\n".join(lines) + "\n")
    return path


def verify_checksums(folder: Path, key: str = "predictor.model") -> int:
    """Check the files listed in ``folder/checksums.sha256``; a folder without one passes.

    Args:
        folder: The model folder.
        key: The configuration key that named the folder, for the error.

    Returns:
        How many files were checked (0 without a checksums file).

    Raises:
        ModelLoadError: A listed file is missing or its bytes differ, or the list is malformed.
    """
    folder = Path(folder)
    listing = folder / CHECKSUMS_FILE
    if not listing.is_file():
        return 0
    checked = 0
    for number, line in enumerate(listing.read_text(errors="replace").splitlines(), 1):
        if not line.strip():
            continue
        digest, sep, name = line.partition("  ")
        if not sep or len(digest) != 64 or not name:
            raise ModelLoadError(str(listing), key, f"line {number} is not '<sha256>  <file>'")
        path = folder / name
        if not path.is_file():
            raise ModelLoadError(
                str(path), key, f"this file of the model is missing (listed in {CHECKSUMS_FILE}); restore it, e.g. with git checkout"
            )
        if file_sha256(path) != digest:
            raise ModelLoadError(
                str(path),
                key,
                f"this file's SHA-256 differs from {CHECKSUMS_FILE}: it is damaged or was replaced; restore it, e.g. with git checkout",
            )
        checked += 1
    return checked
