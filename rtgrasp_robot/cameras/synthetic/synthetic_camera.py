"""A Kinect-like pinhole camera that ray-casts the table scene."""

from __future__ import annotations

import time

import numpy as np

from rtgrasp_robot.cameras.camera import Camera, Frame
from rtgrasp_robot.config.calibration import Calibration
from rtgrasp_robot.geometry.transforms import invert, transform_points
from rtgrasp_robot.scene import TableScene


class SyntheticCamera(Camera):
    """Renders colour and aligned depth of a :class:`TableScene`.

    Args:
        calibration: Intrinsics and ``base_T_camera``; the camera really sits there.
        scene: What it looks at.
        max_depth_m: Depth beyond this is reported invalid (0) [m].
    """

    def __init__(self, calibration: Calibration, scene: TableScene, *, max_depth_m: float = 3.0) -> None:
        super().__init__()
        self.calibration = calibration
        self.scene = scene
        self.max_depth_m = max_depth_m
        k = calibration.intrinsics
        u, v = np.meshgrid(np.arange(k.width_px, dtype=float), np.arange(k.height_px, dtype=float))
        # Rays through pixel centres with unit z in the camera frame: the hit parameter t *is*
        # the z-depth the Kinect reports.
        dirs_camera = np.stack(
            [(u.ravel() - k.cx_px) / k.fx_px, (v.ravel() - k.cy_px) / k.fy_px, np.ones(u.size)], axis=1
        )
        rotation = calibration.base_T_camera[:3, :3]
        self._dirs_base = dirs_camera @ rotation.T
        self._origin_base = calibration.base_T_camera[:3, 3].copy()
        self._camera_T_base = invert(calibration.base_T_camera)
        self._background: tuple[np.ndarray, np.ndarray] | None = None

    def _encode(self, t: np.ndarray, rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        depth_m = np.where(np.isfinite(t) & (t <= self.max_depth_m), np.round(t * 1000.0) / 1000.0, 0.0)
        return depth_m.astype(np.float32), np.round(rgb * 255.0).astype(np.uint8)

    def _object_window(self) -> tuple[slice, slice] | None:
        """Pixel rows and columns that can see the object: its bounding boxes, projected."""
        corners = self.scene.bounding_corners_base()
        if not len(corners):
            return None
        k = self.calibration.intrinsics
        camera = transform_points(self._camera_T_base, corners)
        if np.any(camera[:, 2] <= 1e-3):
            return slice(0, k.height_px), slice(0, k.width_px)
        u = k.fx_px * camera[:, 0] / camera[:, 2] + k.cx_px
        v = k.fy_px * camera[:, 1] / camera[:, 2] + k.cy_px
        u0, u1 = int(np.clip(np.floor(u.min()) - 2, 0, k.width_px)), int(np.clip(np.ceil(u.max()) + 3, 0, k.width_px))
        v0, v1 = int(np.clip(np.floor(v.min()) - 2, 0, k.height_px)), int(np.clip(np.ceil(v.max()) + 3, 0, k.height_px))
        if u0 >= u1 or v0 >= v1:
            return None
        return slice(v0, v1), slice(u0, u1)

    def capture(self) -> Frame:
        """Render the scene as it is now.

        The empty table is rendered once; each capture re-casts only the pixels inside the
        object's projected bounding boxes.
        """
        self._require_connected()
        k = self.calibration.intrinsics
        shape = (k.height_px, k.width_px)
        if self._background is None:
            t, rgb = self.scene.render(self._origin_base, self._dirs_base, table_only=True)
            depth, color = self._encode(t, rgb)
            self._background = depth.reshape(shape), color.reshape(*shape, 3)
        depth_m = self._background[0].copy()
        color_rgb = self._background[1].copy()
        window = self._object_window()
        if window is not None:
            rows, cols = window
            dirs = self._dirs_base.reshape(*shape, 3)[rows, cols].reshape(-1, 3)
            t, rgb = self.scene.render(self._origin_base, dirs)
            depth, color = self._encode(t, rgb)
            depth_m[rows, cols] = depth.reshape(rows.stop - rows.start, cols.stop - cols.start)
            color_rgb[rows, cols] = color.reshape(rows.stop - rows.start, cols.stop - cols.start, 3)
        return Frame(color_rgb=color_rgb, depth_m=depth_m, timestamp_s=time.monotonic())
