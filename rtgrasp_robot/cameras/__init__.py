"""Cameras: one :class:`Camera` interface, backends chosen by name (``camera.type``).

The backends register in :mod:`rtgrasp_robot.workcell.backends`.
"""

from rtgrasp_robot.cameras.camera import Camera, CameraConfig

__all__ = ["Camera", "CameraConfig"]
