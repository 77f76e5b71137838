"""The camera interface: RGB + aligned depth (:class:`~rtgrasp_robot.rgbd.Frame`), and the workcell's 400x400 crop."""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

from rtgrasp_robot.config.builtin import BUILTIN_CALIBRATION, builtin_file
from rtgrasp_robot.config.loader import BackendConfig, setting
from rtgrasp_robot.device import Device
from rtgrasp_robot.errors import CaptureError
from rtgrasp_robot.geometry.calibration_file import CropConfig
from rtgrasp_robot.rgbd import CropView, Frame, crop_frame

if TYPE_CHECKING:
    from rtgrasp_robot.geometry.calibration_file import Intrinsics
    from rtgrasp_robot.objects.object_set import TrialSpec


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
        "calibration",
        help="calibration: the crop saved in the calibration file (`calibrate crop`), else camera.crop; workcell: always camera.crop",
    )

    def scene_calibration(self) -> str | None:
        """For a simulated camera: the calibration file of where it really is (``None``: where the
        workcell's calibration says). Real cameras are where they are."""
        return None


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
