"""One RGB-D capture and the crop of it the predictor sees, shared by the cameras, the simulated
worlds, the predictors and the logs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import CaptureError
from rtgrasp_robot.geometry.calibration_file import CropConfig, Intrinsics


@dataclass(frozen=True)
class Frame:
    """One capture: colour and depth aligned to colour.

    Attributes:
        color_rgb: Colour image, (H, W, 3) uint8, RGB order.
        depth_m: Depth along the optical axis, (H, W) float32 [m]; 0 marks an invalid pixel.
        timestamp_s: Capture time on the camera's clock [s].
    """

    color_rgb: NDArray[np.uint8]
    depth_m: NDArray[np.float32]
    timestamp_s: float = 0.0

    def __post_init__(self) -> None:
        if self.color_rgb.ndim != 3 or self.color_rgb.shape[2] != 3:
            raise ValueError(f"color_rgb must be (H, W, 3), got {self.color_rgb.shape}")
        if self.depth_m.shape != self.color_rgb.shape[:2]:
            raise ValueError(f"depth_m {self.depth_m.shape} is not aligned to color {self.color_rgb.shape[:2]}")


@dataclass(frozen=True)
class CropView:
    """The crop the predictor sees, with the intrinsics that belong to it.

    Attributes:
        color_rgb: (h, w, 3) uint8.
        depth_m: (h, w) float32 [m], 0 = invalid.
        intrinsics: Intrinsics of the crop (principal point shifted by the crop origin).
        u0_px: Crop origin column in the full image [px].
        v0_px: Crop origin row in the full image [px].
    """

    color_rgb: NDArray[np.uint8]
    depth_m: NDArray[np.float32]
    intrinsics: Intrinsics
    u0_px: int
    v0_px: int


def crop_frame(frame: Frame, crop: CropConfig, intrinsics: Intrinsics) -> CropView:
    """Cut the workcell's crop out of a frame.

    Raises:
        CaptureError: The frame does not match the calibrated resolution.
    """
    h, w = frame.depth_m.shape
    if (w, h) != (intrinsics.width_px, intrinsics.height_px):
        raise CaptureError(f"frame is {w}x{h} but the calibration is for {intrinsics.width_px}x{intrinsics.height_px}")
    rows = slice(crop.v0_px, crop.v0_px + crop.height_px)
    cols = slice(crop.u0_px, crop.u0_px + crop.width_px)
    return CropView(
        color_rgb=np.ascontiguousarray(frame.color_rgb[rows, cols]),
        depth_m=np.ascontiguousarray(frame.depth_m[rows, cols]),
        intrinsics=intrinsics.cropped(crop.u0_px, crop.v0_px, crop.width_px, crop.height_px),
        u0_px=crop.u0_px,
        v0_px=crop.v0_px,
    )
