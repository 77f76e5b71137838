"""A Kinect-like RGB-D camera that looks at the simulated world, with optional sensor realism."""

from __future__ import annotations

import numpy as np

from rtgrasp_robot.cameras.camera import Camera
from rtgrasp_robot.cameras.sim.config_sim import SimCameraConfig
from rtgrasp_robot.geometry.calibration_file import Calibration, CropConfig, Intrinsics
from rtgrasp_robot.rgbd import CropView, Frame, crop_frame
from rtgrasp_robot.sim import World


class SimCamera(Camera):
    """Captures the world's render, then adds seeded noise, edge holes and lighting changes.

    Args:
        world: What it looks at.
        calibration: Its intrinsics and ``base_T_camera``; the simulated camera really sits there.
        config: The realism options.
    """

    def __init__(self, world: World, calibration: Calibration, config: SimCameraConfig) -> None:
        super().__init__()
        self.world = world
        self.calibration = calibration
        self.config = config
        self._rng = np.random.default_rng(config.seed)

    def factory_intrinsics(self) -> tuple[Intrinsics, tuple[float, ...]]:
        """The simulated sensor's own intrinsics (those of where it really is)."""
        return self.calibration.intrinsics, tuple(self.calibration.distortion)

    def capture(self) -> Frame:
        """Render the world as it is now."""
        self._require_connected()
        return add_realism(self.world.render(self.calibration), self.config, self._rng)

    def capture_crop(self, crop: CropConfig, intrinsics: Intrinsics) -> CropView:
        """Render only the crop's pixels (the world draws that window alone where it can).

        With a realism option on, the whole frame is rendered and cut as before: the noise is
        drawn over the whole frame and the edge holes look at the crop's outside neighbours, so
        a seeded session gives the same frames either way.
        """
        if realism_on(self.config):
            return super().capture_crop(crop, intrinsics)
        self._require_connected()
        k = self.calibration.intrinsics
        if (k.width_px, k.height_px) != (intrinsics.width_px, intrinsics.height_px):
            return crop_frame(self.capture(), crop, intrinsics)  # crop_frame names the mismatch
        window = self.world.render_window(self.calibration, crop)
        return CropView(
            window.color_rgb,
            window.depth_m,
            intrinsics.cropped(crop.u0_px, crop.v0_px, crop.width_px, crop.height_px),
            crop.u0_px,
            crop.v0_px,
        )


def realism_on(config: SimCameraConfig) -> bool:
    """Whether any sensor-realism option changes the rendered frame."""
    return bool(config.depth_noise_m or config.edge_holes or config.light_variation or config.texture_variation)


def add_realism(frame: Frame, config: SimCameraConfig, rng: np.random.Generator) -> Frame:
    """A frame as a real sensor would give it: the config's depth noise, edge holes, lighting
    and colour noise, drawn from ``rng`` (the frame itself when every option is off).

    Args:
        frame: A clean render.
        config: The realism options (its ``seed`` is not used: ``rng`` is).
        rng: Where the noise comes from.
    """
    cfg = config
    if not realism_on(cfg):
        return frame
    depth = frame.depth_m.copy()
    valid = depth > 0
    if cfg.depth_noise_m:
        noise = rng.normal(0.0, 1.0, depth.shape) * cfg.depth_noise_m * depth**2
        depth = np.where(valid, np.round((depth + noise) * 1000.0) / 1000.0, 0.0).astype(np.float32)
    if cfg.edge_holes:
        jump = np.zeros_like(valid)
        dz_u = np.abs(np.diff(frame.depth_m, axis=1)) > cfg.edge_jump_m
        dz_v = np.abs(np.diff(frame.depth_m, axis=0)) > cfg.edge_jump_m
        jump[:, 1:] |= dz_u
        jump[:, :-1] |= dz_u
        jump[1:, :] |= dz_v
        jump[:-1, :] |= dz_v
        depth[jump] = 0.0
    color = frame.color_rgb.astype(np.float32)
    if cfg.light_variation:
        color *= 1.0 + rng.uniform(-cfg.light_variation, cfg.light_variation)
    if cfg.texture_variation:
        color += rng.normal(0.0, cfg.texture_variation, color.shape)
    return Frame(
        color_rgb=np.clip(np.round(color), 0, 255).astype(np.uint8),
        depth_m=depth.astype(np.float32),
        timestamp_s=frame.timestamp_s,
    )
