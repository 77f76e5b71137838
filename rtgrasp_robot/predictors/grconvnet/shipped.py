"""The shipped GR-ConvNet weights: trained on the workcell-rendered set, inside the package.

``predictor.weights`` left empty loads them. The folder holds the network, its run card, its
validation curve, a card saying how they were made (``README.md``) and ``checksums.sha256``,
which is checked before they load, so a damaged or incomplete install is refused by file name.
"""

from __future__ import annotations

from pathlib import Path

from rtgrasp_robot.errors import ModelLoadError
from rtgrasp_robot.llava.checksums import CHECKSUMS_FILE, verify_checksums

SHIPPED_FOLDER = "weights"
"""The folder of the shipped weights inside this package."""


def shipped_weights(key: str = "predictor.weights") -> Path:
    """The folder of the shipped weights, with every file its checksums list intact.

    Args:
        key: The setting that chose them, for errors.

    Returns:
        The folder (it holds ``grconvnet.safetensors``).

    Raises:
        ModelLoadError: The package is not installed as files, its checksums file is missing, or
            a listed file is missing or damaged.
    """
    from importlib.resources import files

    folder = files(__package__).joinpath(SHIPPED_FOLDER)
    if not isinstance(folder, Path):
        raise ModelLoadError(
            str(folder),
            key,
            "the shipped weights are not files on disk (a zipped install?); install rtgrasp-robot unpacked, or pass --set predictor.weights=RUN_DIR",
        )
    return check_shipped(folder, key)


def check_shipped(folder: Path, key: str = "predictor.weights") -> Path:
    """Check a shipped weights folder against its ``checksums.sha256``, which it must have.

    Args:
        folder: The folder.
        key: The setting that chose it, for errors.

    Returns:
        ``folder``.

    Raises:
        ModelLoadError: The checksums file is missing, or a listed file is missing or damaged.
    """
    if not (folder / CHECKSUMS_FILE).is_file():
        raise ModelLoadError(
            str(folder / CHECKSUMS_FILE),
            key,
            "the shipped weights' checksums file is missing; restore it (git checkout) or reinstall rtgrasp-robot, or pass --set predictor.weights=RUN_DIR",
        )
    verify_checksums(folder, key)
    return folder
