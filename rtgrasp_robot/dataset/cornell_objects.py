"""Which object, and which category, each Cornell image shows.

The object-wise split reads the map from a CSV file::

    # lines starting with '#' are comments
    image_id,object_id,category
    0100,0,mug
    0101,0,mug
    0102,1,screwdriver

``image_id`` is the four-digit Cornell id, ``object_id`` any label shared by the images of one
physical object, ``category`` a key of the reasoning templates. :func:`objects_from_z` proposes it
from Cornell's own ``z.txt`` (image id, object id, description, background, one line per
rectangle): its object ids, and categories mapped from its descriptions, with the descriptions
it could not map listed. Without ``z.txt``, :func:`propose_objects` guesses from consecutive ids
and image similarity. Either way a person reviews the proposal.
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from rtgrasp_robot.config.inputs import read_image, read_text
from rtgrasp_robot.config.outputs import write_text_atomic
from rtgrasp_robot.dataset.cornell import CornellImage
from rtgrasp_robot.errors import ConfigError

HEADER = ("image_id", "object_id", "category")
Z_FILE = "z.txt"
"""Cornell's map of rectangles to images, objects and descriptions, in its processed data."""
UNKNOWN = "unknown"
_BACKGROUND = re.compile(r"^(?:pcdb_?)?\d+(?:r?\.png)?$", re.IGNORECASE)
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
        ConfigError: Missing file, wrong header, a malformed line, or an image mapped twice (named
            by their line numbers in the file).
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(str(path), "", "the object map does not exist; write one with `rtgrasp-robot dataset objects` and review it")
    text = read_text(path, "object map")
    rows = [
        (number, next(csv.reader([line])))
        for number, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not rows or tuple(c.strip() for c in rows[0][1]) != HEADER:
        raise ConfigError(str(path), "header", f"the first line must be {','.join(HEADER)}")
    out: dict[str, ObjectEntry] = {}
    first_line: dict[str, int] = {}
    for number, row in rows[1:]:
        if len(row) != 3 or not all(c.strip() for c in row[:2]):  # an empty category is one still to fill in
            raise ConfigError(str(path), f"line {number}", f"expected image_id,object_id,category, got {','.join(row)!r}")
        image_id, object_id, category = (c.strip() for c in row)
        image_id = image_id.zfill(4)
        if image_id in first_line:
            raise ConfigError(
                str(path),
                f"line {number}",
                f"image {image_id} is mapped twice, on lines {first_line[image_id]} and {number}; keep one line per image",
            )
        first_line[image_id] = number
        out[image_id] = ObjectEntry(object_id, category)
    return out


def write_object_map(path: Path, entries: dict[str, ObjectEntry], note: str = "") -> None:
    """Write a mapping file (with an optional comment block first)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(HEADER)
    for image_id in sorted(entries):
        writer.writerow([image_id, entries[image_id].object_id, entries[image_id].category])
    write_text_atomic(Path(path), note + buffer.getvalue())


def _histogram(path: Path) -> np.ndarray:
    """Hue-saturation histogram of the foreground: pixels far from the border's median colour
    (the table), so that the background, which fills most of a Cornell image, does not decide."""
    image = read_image(path, cv2.IMREAD_COLOR, "Cornell image")
    border = np.concatenate(
        [image[:8].reshape(-1, 3), image[-8:].reshape(-1, 3), image[:, :8].reshape(-1, 3), image[:, -8:].reshape(-1, 3)]
    )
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
        consecutive = previous is not None and previous_id is not None and int(image.image_id) == int(previous_id) + 1
        if not (consecutive and previous is not None and cv2.compareHist(previous, hist, cv2.HISTCMP_CORREL) >= similarity):
            object_index += 1
        out[image.image_id] = ObjectEntry(f"{object_index:03d}", UNKNOWN)
        previous, previous_id = hist, image.image_id
    return out


@dataclass(frozen=True)
class ZProposal:
    """What ``z.txt`` gives for a set of images.

    Attributes:
        entries: Image id to Cornell's object id and the proposed category (``unknown`` where
            the description maps to no template key).
        descriptions: Image id to Cornell's description.
        unmapped: Descriptions without a template key, with their images.
        missing: Images that ``z.txt`` does not list.
    """

    entries: dict[str, ObjectEntry]
    descriptions: dict[str, str]
    unmapped: dict[str, list[str]] = field(default_factory=dict)
    missing: list[str] = field(default_factory=list)

    def note(self) -> str:
        """The comment block that opens the proposed map."""
        lines = [
            "# PROPOSAL written by `rtgrasp-robot dataset objects` from Cornell's z.txt: object ids are Cornell's own,",
            "# categories were mapped from its descriptions to keys of the reasoning templates. Review every line.",
        ]
        if self.unmapped:
            lines.append(f"# {len(self.unmapped)} descriptions map to no template key and are '{UNKNOWN}'; fill them in:")
            lines += [f"#   {text!r}: images {', '.join(images)}" for text, images in sorted(self.unmapped.items())]
        if self.missing:
            lines.append(f"# {len(self.missing)} images are not in z.txt and were grouped by colour similarity: {', '.join(self.missing)}")
        return "\n".join(lines) + "\n"


def read_z_file(path: Path) -> dict[str, tuple[str, str]]:
    """Read Cornell's ``z.txt``: image id to (object id, description).

    Lines are ``image_id object_id description [background]``, one per rectangle, so an image
    repeats; the description may hold spaces.

    Raises:
        ConfigError: Missing file, a malformed line (named by number), or an image listed with two
            objects.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(str(path), "", "no such file; Cornell's processed data ships it as z.txt (image id, object id, description)")
    out: dict[str, tuple[str, str]] = {}
    for number, line in enumerate(read_text(path, "z.txt").splitlines(), start=1):
        fields = line.split()
        if not fields:
            continue
        if len(fields) >= 4 and _BACKGROUND.match(fields[-1]):
            fields = fields[:-1]
        if len(fields) < 3 or not fields[0].isdigit():
            raise ConfigError(str(path), f"line {number}", f"expected 'image_id object_id description [background]', got {line.strip()!r}")
        image_id, object_id, description = fields[0].zfill(4), fields[1], " ".join(fields[2:])
        if image_id in out and out[image_id][0] != object_id:
            raise ConfigError(str(path), f"line {number}", f"image {image_id} is listed with objects {out[image_id][0]} and {object_id}")
        out.setdefault(image_id, (object_id, description))
    return out


def _words(description: str) -> list[str]:
    return [w for w in re.split(r"[^a-z0-9]+", description.lower()) if w]


def _singular(word: str) -> str:
    for plural, single in (("ies", "y"), ("ives", "ife"), ("ches", "ch"), ("shes", "sh"), ("xes", "x"), ("oes", "o"), ("s", "")):
        if word.endswith(plural) and len(word) > len(plural) + 1 and not word.endswith("ss"):
            return word[: -len(plural)] + single
    return word


def propose_category(description: str, categories: Iterable[str]) -> str | None:
    """The template key a Cornell description names, or ``None``.

    Runs of consecutive words are tried longest first (``spray bottle`` before ``bottle``), as
    written and in the singular; among single words the last one wins, the head noun of
    descriptions like ``plastic cup``.
    """
    keys = set(categories)
    words = _words(description)
    for n in range(len(words), 0, -1):
        for start in range(len(words) - n, -1, -1):
            run = words[start : start + n]
            for candidate in ("_".join(run), "_".join([*run[:-1], _singular(run[-1])])):
                if candidate in keys:
                    return candidate
    return None


def objects_from_z(
    images: list[CornellImage], z: dict[str, tuple[str, str]], categories: Iterable[str], *, similarity: float = 0.8
) -> ZProposal:
    """Propose the map from ``z.txt``: Cornell's object ids, categories from its descriptions.

    Images ``z.txt`` does not list are grouped by :func:`propose_objects` (object ids ``x000``...).

    Args:
        images: The loaded Cornell images.
        z: From :func:`read_z_file`.
        categories: The template keys.
        similarity: For the images without a line in ``z.txt``.
    """
    categories = list(categories)
    entries: dict[str, ObjectEntry] = {}
    descriptions: dict[str, str] = {}
    unmapped: dict[str, list[str]] = {}
    missing = [i for i in images if i.image_id not in z]
    for image in images:
        if image.image_id not in z:
            continue
        object_id, description = z[image.image_id]
        category = propose_category(description, categories)
        if category is None:
            unmapped.setdefault(description, []).append(image.image_id)
        entries[image.image_id] = ObjectEntry(object_id, category or UNKNOWN)
        descriptions[image.image_id] = description
    for image_id, entry in propose_objects(missing, similarity=similarity).items():
        entries[image_id] = ObjectEntry(f"x{entry.object_id}", entry.category)
    return ZProposal(entries, descriptions, unmapped, sorted(i.image_id for i in missing))
