"""Replay of RGB + depth frames recorded to a folder."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from rtgrasp_robot.cameras.camera import Camera, Frame
from rtgrasp_robot.errors import CaptureError

if TYPE_CHECKING:
    from rtgrasp_robot.trials.context import TrialSpec

COLOR_NAME = "color.png"
DEPTH_NAME = "depth.png"


def write_frame(folder: Path, frame: Frame) -> None:
    """Write a frame in the layout :class:`FilesCamera` replays.

    Args:
        folder: The trial's frame folder (created if missing).
        frame: The frame; depth is stored as 16-bit millimetres.
    """
    folder.mkdir(parents=True, exist_ok=True)
    bgr = cv2.cvtColor(frame.color_rgb, cv2.COLOR_RGB2BGR)
    depth_mm = np.clip(np.round(frame.depth_m * 1000.0), 0, 65535).astype(np.uint16)
    if not cv2.imwrite(str(folder / COLOR_NAME), bgr) or not cv2.imwrite(
        str(folder / DEPTH_NAME), depth_mm
    ):
        raise OSError(f"could not write frame images to {folder}")


class FilesCamera(Camera):
    """A camera that replays ``<folder>/<trial>/{color,depth}.png``."""

    def __init__(self, folder: Path) -> None:
        super().__init__()
        self.folder = Path(folder)
        self._current: Path | None = None

    def connect(self) -> None:
        """Check the folder exists."""
        if not self.folder.is_dir():
            raise CaptureError(
                f"frame folder '{self.folder}' does not exist; set camera.folder to a folder of "
                "recorded frames (one sub-folder per trial with color.png and depth.png)"
            )
        super().connect()

    def prepare(self, trial: TrialSpec) -> None:
        """Select the frame folder of ``trial`` (or ``default``)."""
        own = self.folder / trial.trial_id
        self._current = own if own.is_dir() else self.folder / "default"

    def capture(self) -> Frame:
        """Read the selected trial's frame.

        Raises:
            CaptureError: The folder or its images are missing or unreadable.
        """
        self._require_connected()
        if self._current is None or not self._current.is_dir():
            raise CaptureError(f"no recorded frame for this trial under '{self.folder}'")
        bgr = cv2.imread(str(self._current / COLOR_NAME), cv2.IMREAD_COLOR)
        depth = cv2.imread(str(self._current / DEPTH_NAME), cv2.IMREAD_UNCHANGED)
        if bgr is None or depth is None:
            raise CaptureError(f"'{self._current}' lacks a readable {COLOR_NAME} and {DEPTH_NAME}")
        if depth.dtype != np.uint16 or depth.ndim != 2:
            raise CaptureError(f"{self._current / DEPTH_NAME} must be a 16-bit single-channel PNG")
        color = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        return Frame(color_rgb=color, depth_m=depth.astype(np.float32) / 1000.0)
