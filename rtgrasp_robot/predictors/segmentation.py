"""The object in a depth crop: the largest blob that stands above the table."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import NoGraspError
from rtgrasp_robot.geometry.deprojection import OBJECT_MIN_HEIGHT_M, crop_points_camera
from rtgrasp_robot.geometry.transforms import transform_points
from rtgrasp_robot.rgbd import CropView

MIN_HEIGHT_M = OBJECT_MIN_HEIGHT_M
"""Pixels this far above the table belong to objects [m]."""
MIN_PIXELS = 30
"""The smallest object blob that counts [px]."""


@dataclass(frozen=True)
class Blob:
    """The object's pixels in a crop.

    Attributes:
        mask: ``(H, W)`` bool, the blob's pixels.
        points_base: ``(H, W, 3)`` every crop pixel's point in the base frame [m].
        height_m: ``(H, W)`` every pixel's height above the table [m].
    """

    mask: NDArray[np.bool_]
    points_base: NDArray[np.float64]
    height_m: NDArray[np.float64]

    def pixels_uv(self) -> NDArray[np.float64]:
        """The blob's pixels as ``(N, 2)`` ``(u, v)`` crop coordinates [px]."""
        rows, cols = np.nonzero(self.mask)
        return np.stack([cols, rows], axis=1).astype(np.float64)


def largest_blob(
    crop: CropView, base_T_camera: NDArray, table_z_m: float, *, min_height_m: float = MIN_HEIGHT_M, min_pixels: int = MIN_PIXELS
) -> Blob:
    """The largest 8-connected blob of pixels more than ``min_height_m`` above the table.

    Args:
        crop: The depth crop and its intrinsics.
        base_T_camera: Camera pose in the base frame.
        table_z_m: Height of the table top in the base frame [m].
        min_height_m: Pixels this far above the table belong to objects [m].
        min_pixels: The smallest blob that counts [px].

    Raises:
        NoGraspError: Nothing stands on the table, or the largest blob is smaller than ``min_pixels``.
    """
    import cv2

    points_base = transform_points(base_T_camera, crop_points_camera(crop.depth_m, crop.intrinsics))
    height = points_base[..., 2] - table_z_m
    mask = (crop.depth_m > 0) & (height > min_height_m)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    if count <= 1:
        raise NoGraspError("nothing stands above the table in the crop")
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[largest, cv2.CC_STAT_AREA] < min_pixels:
        raise NoGraspError(f"the largest blob above the table has only {stats[largest, cv2.CC_STAT_AREA]} px")
    return Blob(labels == largest, points_base, height)
