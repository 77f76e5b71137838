"""Why each negative rectangle of an image fails, where the data knows: ``pcdXXXXcneg_kinds.txt``.

``dataset sim`` knows why each of its negative grasps fails (:attr:`~rtgrasp_robot.dataset.sim_grasps.Grasp.failure`:
off the object, too wide, the hand coming down on it, the wrong part, ...) and writes it beside
``pcdXXXXcneg.txt``: one :class:`~rtgrasp_robot.answer.feedback.FailureKind` value a line, one line
per rectangle, in the rectangles' order. ``dataset build`` reads it to word a correction
dialogue's feedback as ``run --attempts`` words that failure; Cornell's own trees have no such
file, and their negatives get the generic words.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from rtgrasp_robot.answer.feedback import FailureKind
from rtgrasp_robot.errors import ConfigError


def kinds_path(negatives_path: Path) -> Path:
    """The kinds file beside a ``pcdXXXXcneg.txt``."""
    negatives_path = Path(negatives_path)
    return negatives_path.with_name(negatives_path.stem + "_kinds.txt")


def write_negative_kinds(negatives_path: Path, kinds: Sequence[FailureKind]) -> None:
    """Write the kinds of the rectangles written to ``negatives_path``, in their order."""
    kinds_path(negatives_path).write_text("".join(f"{FailureKind(kind).value}\n" for kind in kinds))


def read_negative_kinds(negatives_path: Path, count: int) -> tuple[FailureKind, ...] | None:
    """The kinds of an image's ``count`` negative rectangles, or ``None`` where no kinds file is.

    Raises:
        ConfigError: The file does not hold one known kind per rectangle.
    """
    path = kinds_path(negatives_path)
    if not path.is_file():
        return None
    try:
        lines = [line.strip() for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(str(path), "", f"cannot be read ({getattr(err, 'strerror', None) or err})") from None
    if len(lines) != count:
        raise ConfigError(
            str(path),
            "",
            f"holds {len(lines)} kinds for the {count} rectangles of {Path(negatives_path).name}; "
            "write the tree again with `dataset sim`, or delete the file",
        )
    try:
        return tuple(FailureKind(line) for line in lines)
    except ValueError as err:
        raise ConfigError(str(path), "", f"{err}; use one of {', '.join(FailureKind)}") from None
