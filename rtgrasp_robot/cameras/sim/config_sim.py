"""Config of the ``sim`` camera."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from rtgrasp_robot.cameras.camera import CameraConfig
from rtgrasp_robot.config.loader import setting

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.cameras.sim.sim_camera import SimCamera


@CameraConfig.register("sim")
@dataclass(frozen=True, kw_only=True)
class SimCameraConfig(CameraConfig):
    """An Azure-Kinect-like camera in the simulated world, at the calibrated pose.

    Colour is 1280x720 with the calibration's intrinsics; depth is aligned to colour in
    millimetres, 0 where invalid, as the Kinect's transformed depth gives it. The sensor-realism
    options are off by default and seeded.
    """

    depth_noise_m: float = setting(0.0, help="depth noise std at 1 m; grows with depth squared [m]", ge=0.0, le=0.05)
    edge_holes: bool = setting(False, help="invalidate depth at depth discontinuities, as time-of-flight sensors do")
    edge_jump_m: float = setting(0.01, help="depth step between neighbours that counts as an edge [m]", gt=0.0, le=0.5)
    light_variation: float = setting(0.0, help="random brightness gain, +- this fraction per capture", ge=0.0, le=0.5)
    texture_variation: float = setting(0.0, help="per-pixel colour noise, std in 8-bit levels", ge=0.0, le=50.0)
    seed: int = setting(0, help="seed of the realism noise")
    truth: str = setting(
        "",
        help="calibration file of where the simulated camera really is; empty: exactly where camera.calibration says (a perfect calibration)",
        path=True,
    )

    def scene_calibration(self) -> str | None:
        """The file named by :attr:`truth`, if any."""
        return self.truth or None

    def make(self, context: BuildContext) -> SimCamera:
        """Build the camera; it needs a simulated world (driver ``mock``)."""
        from rtgrasp_robot.cameras.sim.sim_camera import SimCamera

        if context.world is None:
            raise ValueError("the sim camera looks at a simulated world; use it with driver 'mock'")
        return SimCamera(context.world, context.scene_calibration or context.calibration, self)
