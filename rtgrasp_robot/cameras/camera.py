"""The camera interface: RGB + aligned depth, and the workcell's 400x400 crop."""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.config.builtin import BUILTIN_CALIBRATION, builtin_file
from rtgrasp_robot.config.calibration import CropConfig
from rtgrasp_robot.config.loader import BackendConfig, setting
from rtgrasp_robot.device import Device
from rtgrasp_robot.errors import CaptureError

if TYPE_CHECKING:
    from rtgrasp_robot.config.calibration import Intrinsics
    from rtgrasp_robot.config.objects import TrialSpec


@dataclass(frozen=True, kw_only=True)
class CameraConfig(BackendConfig):
    """Settings shared by every camera backend."""

    kind = "camera"
    calibration: str = setting(
        str(builtin_file(BUILTIN_CALIBRATION)),
        help="calibration file with intrinsics and base_T_camera (default: the built-in simulated camera's, its ground truth)",
        path=True,
    )
    crop: CropConfig = field(default_factory=CropConfig)
    crop_source: Literal["calibration", "workcell"] = setting(
        "calibration", help="calibration: the crop saved in the calibration file (`calibrate crop`), else camera.crop; workcell: always camera.crop"
    )

    def scene_calibration(self) -> str | None:
        """For a simulated camera: the calibration file of where it really is (``None``: where the
        workcell's calibration says). Real cameras are where they are."""
        return None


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
            raise ValueError(
                f"depth_m {self.depth_m.shape} is not aligned to color {self.color_rgb.shape[:2]}"
            )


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
        raise CaptureError(
            f"frame is {w}x{h} but the calibration is for "
            f"{intrinsics.width_px}x{intrinsics.height_px}"
        )
    rows = slice(crop.v0_px, crop.v0_px + crop.height_px)
    cols = slice(crop.u0_px, crop.u0_px + crop.width_px)
    return CropView(
        color_rgb=np.ascontiguousarray(frame.color_rgb[rows, cols]),
        depth_m=np.ascontiguousarray(frame.depth_m[rows, cols]),
        intrinsics=intrinsics.cropped(crop.u0_px, crop.v0_px, crop.width_px, crop.height_px),
        u0_px=crop.u0_px,
        v0_px=crop.v0_px,
    )


class Camera(Device):
    """An RGB-D camera. Use as a context manager, or call :meth:`connect` first."""

    not_connected_error = CaptureError

    def prepare(self, trial: TrialSpec) -> None:
        """Hook called when a trial starts; file replays use it to pick the trial's frame."""

    def factory_intrinsics(self) -> tuple[Intrinsics, tuple[float, ...]] | None:
        """The colour camera's intrinsics and distortion as the device reports them (``None``:
        the device does not report them; the calibration file's are used)."""
        return None

    @abc.abstractmethod
    def capture(self) -> Frame:
        """Return the latest frame.

        Raises:
            CaptureError: No frame could be delivered.
        """

    def capture_crop(self, crop: CropConfig, intrinsics: Intrinsics) -> CropView:
        """The workcell's crop of the latest frame; a camera that can deliver the crop alone
        (a simulated one renders only its pixels) overrides this.

        Args:
            crop: Where the crop lies in the full image [px].
            intrinsics: The calibrated intrinsics of the full image.

        Raises:
            CaptureError: No frame could be delivered, or it does not match the calibrated resolution.
        """
        return crop_frame(self.capture(), crop, intrinsics)
