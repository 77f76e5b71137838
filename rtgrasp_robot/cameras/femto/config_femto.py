"""Config of the ``femto`` camera."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from rtgrasp_robot.cameras.camera import CameraConfig
from rtgrasp_robot.config.loader import setting

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.cameras.femto.femto_camera import FemtoCamera


@CameraConfig.register("femto")
@dataclass(frozen=True, kw_only=True)
class FemtoCameraConfig(CameraConfig):
    """An Orbbec Femto Bolt (pyorbbecsdk2, extra ``femto``): 1280x720 RGB, depth aligned to colour, factory intrinsics."""

    serial: str = setting("", help="serial number of the camera to open; empty: the first one found")
    fps: Literal[5, 15, 30] = setting(30, help="frame rate [Hz]")
    timeout_s: float = setting(2.0, help="longest wait for a frame before it is an error [s]", gt=0.0, le=30.0)

    def make(self, context: BuildContext) -> FemtoCamera:
        """Build the camera (pyorbbecsdk is imported when it connects)."""
        from rtgrasp_robot.cameras.femto.femto_camera import FemtoCamera

        return FemtoCamera(self)
