"""A Kinect-like RGB-D camera that looks at the simulated world, with optional sensor realism."""

from __future__ import annotations

import numpy as np

from rtgrasp_robot.cameras.camera import Camera, Frame
from rtgrasp_robot.cameras.sim.config_sim import SimCameraConfig
from rtgrasp_robot.config.calibration import Calibration, Intrinsics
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


def add_realism(frame: Frame, config: SimCameraConfig, rng: np.random.Generator) -> Frame:
    """A frame as a real sensor would give it: the config's depth noise, edge holes, lighting
    and colour noise, drawn from ``rng`` (the frame itself when every option is off).

    Args:
        frame: A clean render.
        config: The realism options (its ``seed`` is not used: ``rng`` is).
        rng: Where the noise comes from.
    """
    cfg = config
    if not (cfg.depth_noise_m or cfg.edge_holes or cfg.light_variation or cfg.texture_variation):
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
