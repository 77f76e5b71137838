"""A square window of the crop around the object, which a model sees enlarged.

The crop shows the table around the object; a small model that sees the whole 400 px crop at its
input size (160 px for the shipped one) has few pixels on the object: a mug's handle is a few
pixels. :class:`ObjectWindow` cuts a square of at least ``side_px`` crop pixels centred on the
object, and grows it to hold the whole object with a margin; the model then sees that square at
its input size. The same window is cut when the training data is built (``dataset build
--object-window``) and when the trained model predicts, so the model meets one scale.

A window never reaches outside the crop: near an edge it slides inwards, so the object is then
off-centre in it. Scaling is the same in x and y, so an angle in the window is the angle in
the crop.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import ConfigError

WINDOW_FILE = "object_window.json"
"""Where a model trained on windows keeps the window's smallest side (``train`` writes it)."""
WINDOW_FILE_FORMAT = "rtgrasp-object-window/1"
WINDOW_IMAGE_PX = 400
"""The size a window is resampled to, that of the paper's crops; the model's processor then
resizes it to the model's input."""
WINDOW_MARGIN = 1.25
"""A window is at least this many times the object's larger extent."""


@dataclass(frozen=True)
class ObjectWindow:
    """A square window of a crop.

    Attributes:
        u0_px: Left edge, in crop pixels [px].
        v0_px: Top edge, in crop pixels [px].
        side_px: Width and height, in crop pixels [px].
    """

    u0_px: float
    v0_px: float
    side_px: float

    def crop_from_window(self, out_px: int) -> NDArray[np.float64]:
        """The 2x3 affine map from the pixels of the window's ``out_px`` image to crop pixels."""
        scale = self.side_px / out_px
        return np.array([[scale, 0.0, self.u0_px], [0.0, scale, self.v0_px]])

    def window_from_crop(self, out_px: int) -> NDArray[np.float64]:
        """The 2x3 affine map from crop pixels to the pixels of the window's ``out_px`` image."""
        scale = out_px / self.side_px
        return np.array([[scale, 0.0, -self.u0_px * scale], [0.0, scale, -self.v0_px * scale]])

    def cut(self, image: NDArray, out_px: int) -> NDArray:
        """The window of ``image`` (a crop) resampled to ``out_px`` x ``out_px``."""
        return cv2.warpAffine(
            image, self.window_from_crop(out_px), (out_px, out_px), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
        )

    def to_crop(self, x: float, y: float, crop_size_px: tuple[int, int]) -> tuple[float, float]:
        """A point normalised by the window's size, normalised by the crop's ``(width, height)``."""
        width_px, height_px = crop_size_px
        return (self.u0_px + x * self.side_px) / width_px, (self.v0_px + y * self.side_px) / height_px


def window_around(
    centre_px: tuple[float, float], extent_px: float, crop_size_px: tuple[int, int], side_px: float, margin: float = WINDOW_MARGIN
) -> ObjectWindow:
    """The window centred on an object, slid inside the crop.

    Args:
        centre_px: The object's centre ``(u, v)`` in crop pixels [px].
        extent_px: The object's larger extent in crop pixels [px].
        crop_size_px: The crop's ``(width, height)`` [px].
        side_px: The smallest side of the window [px].
        margin: The window is at least ``margin`` times ``extent_px``.

    Raises:
        ValueError: A side or margin that is not positive.
    """
    if side_px <= 0 or margin <= 0:
        raise ValueError(f"a window needs a positive side and margin, got {side_px} and {margin}")
    width_px, height_px = crop_size_px
    side = min(max(float(side_px), margin * float(extent_px)), float(min(width_px, height_px)))
    u0 = min(max(centre_px[0] - side / 2, 0.0), width_px - side)
    v0 = min(max(centre_px[1] - side / 2, 0.0), height_px - side)
    return ObjectWindow(u0, v0, side)


def box_centre_extent(points_px: NDArray) -> tuple[tuple[float, float], float]:
    """The centre and larger side of the axis-aligned box of ``(N, 2)`` pixel points [px]."""
    lo, hi = np.min(points_px, axis=0), np.max(points_px, axis=0)
    centre = (lo + hi) / 2
    return (float(centre[0]), float(centre[1])), float(np.max(hi - lo))


def write_window_file(folder: Path, side_px: float) -> Path:
    """Record in ``folder`` (a model or run folder) the smallest window side its model was trained on [px]."""
    path = Path(folder) / WINDOW_FILE
    path.write_text(json.dumps({"format": WINDOW_FILE_FORMAT, "side_px": float(side_px), "margin": WINDOW_MARGIN}) + "\n")
    return path


def read_window_file(folder: Path) -> float | None:
    """The smallest window side recorded in ``folder`` [px], or ``None`` where there is no record.

    Raises:
        ConfigError: The record is malformed.
    """
    path = Path(folder) / WINDOW_FILE
    if not path.is_file():
        return None
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ConfigError(str(path), "", f"not valid JSON ({err}); rewrite it or delete it and set predictor.object_window") from None
    if not isinstance(doc, dict) or doc.get("format") != WINDOW_FILE_FORMAT:
        raise ConfigError(str(path), "format", f"expected {WINDOW_FILE_FORMAT!r}")
    side = doc.get("side_px")
    if not isinstance(side, (int, float)) or not math.isfinite(side) or not 0 < side <= 4096:
        raise ConfigError(str(path), "side_px", f"must be a positive number of crop pixels, got {side!r}")
    if doc.get("margin", WINDOW_MARGIN) != WINDOW_MARGIN:
        raise ConfigError(
            str(path), "margin", f"this version cuts windows with margin {WINDOW_MARGIN}, the model was trained with {doc.get('margin')!r}"
        )
    return float(side)
