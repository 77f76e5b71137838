"""Config of the ``k4a`` camera."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from rtgrasp_robot.cameras.camera import CameraConfig
from rtgrasp_robot.config.loader import setting

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.cameras.k4a.k4a_camera import K4aCamera


@CameraConfig.register("k4a")
@dataclass(frozen=True, kw_only=True)
class K4aCameraConfig(CameraConfig):
    """An Azure Kinect (pyk4a, extra ``k4a``): 720p colour, depth transformed to colour, factory intrinsics.

    With ``recording`` set, frames come from an MKV recorded with ``k4arecorder`` instead of a
    live device, through the same interface (each capture is the next frame of the recording).
    """

    device_id: int = setting(0, help="which connected Azure Kinect (0 = the first)", ge=0)
    depth_mode: Literal["NFOV_UNBINNED", "NFOV_2X2BINNED", "WFOV_2X2BINNED", "WFOV_UNBINNED"] = setting(
        "NFOV_UNBINNED", help="depth mode; the paper's set-up uses the narrow field of view"
    )
    fps: Literal[5, 15, 30] = setting(30, help="frame rate [Hz]")
    timeout_s: float = setting(2.0, help="longest wait for a frame before it is an error [s]", gt=0.0, le=30.0)
    recording: str = setting("", help="an MKV recording to play back instead of a live device", path=True)

    def make(self, context: BuildContext) -> K4aCamera:
        """Build the camera (pyk4a is imported when it connects)."""
        from rtgrasp_robot.cameras.k4a.k4a_camera import K4aCamera

        return K4aCamera(self, context.resolve(self.recording) if self.recording else None)
