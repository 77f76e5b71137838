"""Config of the ``synthetic`` camera."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from rtgrasp_robot.cameras.camera import CameraConfig
from rtgrasp_robot.config.loader import setting

if TYPE_CHECKING:
    from rtgrasp_robot.cameras.synthetic.synthetic_camera import SyntheticCamera
    from rtgrasp_robot.trials.context import BuildContext


@CameraConfig.register("synthetic")
@dataclass(frozen=True, kw_only=True)
class SyntheticCameraConfig(CameraConfig):
    """Render the mock workcell's table scene from the calibrated camera pose.

    The camera is ideal: its true pose and intrinsics are the calibration's, depth is exact
    z-depth quantised to millimetres (as a Kinect reports it), and nothing beyond
    ``max_depth_m`` is valid.
    """

    max_depth_m: float = setting(3.0, help="farthest valid depth [m]", gt=0.0, le=10.0)

    def make(self, context: BuildContext) -> SyntheticCamera:
        """Build the camera; it needs the mock workcell's scene."""
        from rtgrasp_robot.cameras.synthetic.synthetic_camera import SyntheticCamera

        if context.scene is None:
            raise ValueError("the synthetic camera renders the mock scene; use it with driver 'mock'")
        return SyntheticCamera(context.calibration, context.scene, max_depth_m=self.max_depth_m)
