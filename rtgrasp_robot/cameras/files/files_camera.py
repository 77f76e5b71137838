"""Replay of RGB + depth frames recorded to a folder."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from rtgrasp_robot.cameras.camera import Camera
from rtgrasp_robot.errors import CaptureError, ConfigError
from rtgrasp_robot.rgbd import Frame

if TYPE_CHECKING:
    from rtgrasp_robot.objects.object_set import TrialSpec

COLOR_NAME = "color.png"
DEPTH_NAME = "depth.png"
DEFAULT_FOLDER = "default"
KEY = "camera.folder"
LAYOUT = f"a folder of recorded frames: one sub-folder per trial (<object>-<placement>) or '{DEFAULT_FOLDER}', each with {COLOR_NAME} and {DEPTH_NAME}"


def check_frame_folder(folder: Path, trial_ids: Sequence[str] = ()) -> None:
    """Check that ``folder`` holds recorded frames, and one for a trial of ``trial_ids``.

    Args:
        folder: The resolved ``camera.folder``.
        trial_ids: The session's trials (``<object>-<placement>``); empty: any frame will do.

    Raises:
        ConfigError: Naming ``camera.folder`` and what to point it at.
    """
    folder = Path(folder)
    if not folder.exists():
        raise ConfigError("<workcell>", KEY, f"the folder '{folder}' does not exist; set camera.folder to {LAYOUT}")
    if not folder.is_dir():
        raise ConfigError("<workcell>", KEY, f"'{folder}' is a file, not a folder; set camera.folder to {LAYOUT}")
    try:
        frames = {p.name for p in folder.iterdir() if (p / COLOR_NAME).is_file() and (p / DEPTH_NAME).is_file()}
    except OSError as err:
        raise ConfigError(
            "<workcell>", KEY, f"the folder '{folder}' cannot be read ({err.strerror or err}); check its permissions"
        ) from None
    if not frames:
        raise ConfigError("<workcell>", KEY, f"the folder '{folder}' holds no recorded frame; set camera.folder to {LAYOUT}")
    if trial_ids and DEFAULT_FOLDER not in frames and not frames.intersection(trial_ids):
        raise ConfigError(
            "<workcell>",
            KEY,
            f"the folder '{folder}' holds no frame for this session's trials (e.g. '{trial_ids[0]}/') and no '{DEFAULT_FOLDER}/'; "
            "record frames named like the trials, or point camera.folder at the right folder",
        )


def write_frame(folder: Path, frame: Frame) -> None:
    """Write a frame in the layout :class:`FilesCamera` replays.

    Args:
        folder: The trial's frame folder (created if missing).
        frame: The frame; depth is stored as 16-bit millimetres.
    """
    folder.mkdir(parents=True, exist_ok=True)
    bgr = cv2.cvtColor(frame.color_rgb, cv2.COLOR_RGB2BGR)
    depth_mm = np.clip(np.round(frame.depth_m * 1000.0), 0, 65535).astype(np.uint16)
    if not cv2.imwrite(str(folder / COLOR_NAME), bgr) or not cv2.imwrite(str(folder / DEPTH_NAME), depth_mm):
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
        self._current = own if own.is_dir() else self.folder / DEFAULT_FOLDER

    def capture(self) -> Frame:
        """Read the selected trial's frame.

        Raises:
            CaptureError: The folder or its images are missing or unreadable.
        """
        self._require_connected()
        if self._current is None or not self._current.is_dir():
            raise CaptureError(f"no recorded frame for this trial under '{self.folder}'")
        color_path, depth_path = self._current / COLOR_NAME, self._current / DEPTH_NAME
        bgr = cv2.imread(str(color_path), cv2.IMREAD_COLOR)
        depth = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
        if bgr is None:
            raise CaptureError(f"{color_path} is missing or not a readable image")
        if depth is None:
            raise CaptureError(f"{depth_path} is missing or not a readable image")
        if depth.dtype != np.uint16 or depth.ndim != 2:
            raise CaptureError(f"{depth_path} must be a 16-bit single-channel PNG")
        if depth.shape != bgr.shape[:2]:
            raise CaptureError(
                f"{depth_path} is {depth.shape[1]}x{depth.shape[0]} but {color_path} is {bgr.shape[1]}x{bgr.shape[0]}; depth must be aligned to colour"
            )
        color = np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8)  # 8-bit already: no copy
        return Frame(color_rgb=color, depth_m=depth.astype(np.float32) / 1000.0)
