"""Cameras: one :class:`Camera` interface, backends chosen by name (``camera.type``)."""

from rtgrasp_robot.cameras.camera import Camera, CameraConfig, CropConfig, CropView, Frame, crop_frame
from rtgrasp_robot.cameras.files import config_files as _files  # noqa: F401  (registers "files")
from rtgrasp_robot.cameras.sim import config_sim as _sim  # noqa: F401
from rtgrasp_robot.cameras.k4a import config_k4a as _k4a  # noqa: F401  (registers "k4a"; pyk4a loads on connect)
from rtgrasp_robot.cameras.femto import config_femto as _femto  # noqa: F401  (registers "femto")

__all__ = ["Camera", "CameraConfig", "CropConfig", "CropView", "Frame", "crop_frame"]
