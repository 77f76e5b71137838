"""Cameras: one :class:`Camera` interface, backends chosen by name (``camera.type``)."""

from rtgrasp_robot.cameras.camera import Camera, CameraConfig, CropConfig, CropView, Frame, crop_frame
from rtgrasp_robot.cameras.files import config_files as _files  # noqa: F401  (registers "files")
from rtgrasp_robot.cameras.sim import config_sim as _sim  # noqa: F401

__all__ = ["Camera", "CameraConfig", "CropConfig", "CropView", "Frame", "crop_frame"]
