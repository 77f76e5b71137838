"""Which object, and which category, each Cornell image shows.

Cornell ships no reliable map, so the object-wise split reads one from a CSV file::

    # lines starting with '#' are comments
    image_id,object_id,category
    0100,0,mug
    0101,0,mug
    0102,1,screwdriver

``image_id`` is the four-digit Cornell id, ``object_id`` any label shared by the images of one
physical object, ``category`` a key of the reasoning templates. :func:`propose_objects` writes a
first guess from consecutive ids and image similarity, for a person to correct.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from rtgrasp_robot.dataset.cornell import CornellImage
from rtgrasp_robot.errors import ConfigError

HEADER = ("image_id", "object_id", "category")
PROPOSAL_NOTE = (
    "# PROPOSAL written by `rtgrasp-robot dataset objects`: images were grouped by consecutive ids and\n"
    "# colour-histogram similarity, and every category is 'unknown'. Review every line, merge or split\n"
    "# objects and fill in the categories (keys of the reasoning templates) before building the dataset.\n"
)


@dataclass(frozen=True)
class ObjectEntry:
    """One image's object and category."""

    object_id: str
    category: str


def read_object_map(path: Path) -> dict[str, ObjectEntry]:
    """Read a mapping file.

    Raises:
        ConfigError: Missing file, wrong header, or a malformed line (named by number).
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(str(path), "", "the object map does not exist; write one with `rtgrasp-robot dataset objects` and review it")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(str(path), "", f"is not UTF-8 text (byte {err.object[err.start]:#04x} at offset {err.start}); is it the object map?") from None
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    rows = list(csv.reader(lines))
    if not rows or tuple(c.strip() for c in rows[0]) != HEADER:
        raise ConfigError(str(path), "header", f"the first line must be {','.join(HEADER)}")
    out = {}
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != 3 or not all(c.strip() for c in row):
            raise ConfigError(str(path), f"row {number}", f"expected image_id,object_id,category, got {','.join(row)!r}")
        image_id, object_id, category = (c.strip() for c in row)
        out[image_id.zfill(4)] = ObjectEntry(object_id, category)
    return out


def write_object_map(path: Path, entries: dict[str, ObjectEntry], note: str = "") -> None:
    """Write a mapping file (with an optional comment block first)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(HEADER)
    for image_id in sorted(entries):
        writer.writerow([image_id, entries[image_id].object_id, entries[image_id].category])
    Path(path).write_text(note + buffer.getvalue())


def _histogram(path: Path) -> np.ndarray:
    """Hue-saturation histogram of the foreground: pixels far from the border's median colour
    (the table), so that the background, which fills most of a Cornell image, does not decide."""
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    border = np.concatenate([image[:8].reshape(-1, 3), image[-8:].reshape(-1, 3), image[:, :8].reshape(-1, 3), image[:, -8:].reshape(-1, 3)])
    distance = np.linalg.norm(image.astype(np.float32) - np.median(border, axis=0), axis=2)
    mask = (distance > 40).astype(np.uint8)
    if mask.sum() < 50:
        mask = None
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    hist = cv2.calcHist([hsv], [0, 1], mask, [30, 32], [0, 180, 0, 256])
    return cv2.normalize(hist, hist).flatten()


def propose_objects(images: list[CornellImage], *, similarity: float = 0.8) -> dict[str, ObjectEntry]:
    """Group images into objects: an image continues the previous image's object when its id is
    the next one and its foreground's colour histogram correlates above ``similarity``.

    Returns:
        A proposal; every category is ``unknown``.
    """
    out: dict[str, ObjectEntry] = {}
    object_index, previous, previous_id = -1, None, None
    for image in sorted(images, key=lambda i: i.image_id):
        hist = _histogram(image.rgb_path)
        consecutive = previous_id is not None and int(image.image_id) == int(previous_id) + 1
        if not (consecutive and cv2.compareHist(previous, hist, cv2.HISTCMP_CORREL) >= similarity):
            object_index += 1
        out[image.image_id] = ObjectEntry(f"{object_index:03d}", "unknown")
        previous, previous_id = hist, image.image_id
    return out
