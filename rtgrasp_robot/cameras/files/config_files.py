"""Config of the ``files`` camera."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from rtgrasp_robot.cameras.camera import CameraConfig
from rtgrasp_robot.config.loader import setting

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.cameras.files.files_camera import FilesCamera


@CameraConfig.register("files")
@dataclass(frozen=True, kw_only=True)
class FilesCameraConfig(CameraConfig):
    """Replay frames from ``folder``.

    The folder holds one sub-folder per trial, named like the trial (``<object>-<placement>``,
    placements counted from 1), each with ``color.png`` (8-bit RGB) and ``depth.png`` (16-bit,
    millimetres, 0 = invalid, as the Azure Kinect's depth-to-colour transform gives it). A folder
    named ``default`` serves trials that have no folder of their own.
    """

    folder: str = setting("frames", help="folder of recorded frames", path=True)

    def make(self, context: BuildContext) -> FilesCamera:
        """Build the camera, once its folder holds frames for the session.

        Raises:
            ConfigError: ``folder`` is missing, not a folder, unreadable, or holds no frame for
                any of the session's trials (and no ``default``).
        """
        from rtgrasp_robot.cameras.files.files_camera import FilesCamera, check_frame_folder

        folder = context.resolve(self.folder)
        trial_ids = [f"{obj.name}-{k + 1}" for obj in context.objects for k in range(len(obj.placements))]
        check_frame_folder(folder, trial_ids)
        return FilesCamera(folder)
