"""Camera calibration files: intrinsics and the hand-eye result ``base_T_camera``.

A calibration file is YAML::

    format: rtgrasp-calibration/1
    name: mock
    base_T_camera:          # p_base = base_T_camera @ p_camera
      - [r11, r12, r13, x_m]
      - [r21, r22, r23, y_m]
      - [r31, r32, r33, z_m]
      - [0, 0, 0, 1]
    intrinsics: {width_px: 1280, height_px: 720, fx_px: 607.5, fy_px: 607.5, cx_px: 639.5, cy_px: 365.5}
    distortion: [k1, k2, p1, p2, k3]   # OpenCV order; the colour image is assumed undistorted

The camera frame is OpenCV's optical frame: x right, y down, z forward out of the lens.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.config.loader import load, load_yaml_file, setting
from rtgrasp_robot.errors import ConfigError, MissingFileError

if TYPE_CHECKING:
    from rtgrasp_robot.cameras.camera import CropConfig

CALIBRATION_FORMAT = "rtgrasp-calibration/1"

HOW_TO_MAKE = (
    "Write one in the format of calibration/README.md (calibration/sim.yaml is an example), "
    "or set camera.calibration in the workcell file to an existing calibration."
)


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of the colour image."""

    width_px: int = setting(help="image width [px]", gt=0)
    height_px: int = setting(help="image height [px]", gt=0)
    fx_px: float = setting(help="focal length along x [px]", gt=0)
    fy_px: float = setting(help="focal length along y [px]", gt=0)
    cx_px: float = setting(help="principal point x [px]")
    cy_px: float = setting(help="principal point y [px]")

    @property
    def matrix(self) -> NDArray[np.float64]:
        """The 3x3 camera matrix K."""
        return np.array(
            [[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px], [0.0, 0.0, 1.0]]
        )

    def cropped(self, u0_px: int, v0_px: int, width_px: int, height_px: int) -> Intrinsics:
        """Intrinsics of a crop of this image: the principal point shifts by the crop origin."""
        return dataclasses.replace(
            self,
            width_px=width_px,
            height_px=height_px,
            cx_px=self.cx_px - u0_px,
            cy_px=self.cy_px - v0_px,
        )


@dataclass(frozen=True)
class CalibrationFile:
    """The on-disk schema of a calibration file."""

    format: str = setting(help=f"must be {CALIBRATION_FORMAT}")
    name: str = setting(help="name of the workcell this calibration belongs to")
    base_T_camera: tuple[tuple[float, float, float, float], ...] = setting(
        help="4x4 transform, camera optical frame to robot base frame", length=4
    )
    intrinsics: Intrinsics = setting()
    distortion: tuple[float, ...] = setting((0.0, 0.0, 0.0, 0.0, 0.0), length=5)

    def __post_init__(self) -> None:
        if self.format != CALIBRATION_FORMAT:
            raise ValueError(f"format is {self.format!r}; this version reads {CALIBRATION_FORMAT!r}")
        matrix = np.array(self.base_T_camera)
        rotation = matrix[:3, :3]
        if not np.allclose(matrix[3], [0, 0, 0, 1], atol=1e-9):
            raise ValueError("base_T_camera: the last row must be [0, 0, 0, 1]")
        if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-5) or np.linalg.det(rotation) < 0:
            raise ValueError("base_T_camera: the upper-left 3x3 block is not a rotation matrix")


@dataclass(frozen=True)
class Calibration:
    """A loaded camera calibration.

    Attributes:
        name: Workcell name.
        base_T_camera: 4x4 transform from the camera's optical frame to the robot base [m].
        intrinsics: Colour-camera intrinsics.
        distortion: OpenCV distortion coefficients (k1, k2, p1, p2, k3).
        path: The file it was read from.
    """

    name: str
    base_T_camera: NDArray[np.float64]
    intrinsics: Intrinsics
    distortion: tuple[float, ...]
    path: Path


def load_calibration(path: Path, source: str = "<workcell>", key: str = "camera.calibration") -> Calibration:
    """Read and validate a calibration file.

    Args:
        path: The calibration YAML.
        source: The workcell file that named it, for the error message.
        key: The workcell key that named it.

    Returns:
        The calibration.

    Raises:
        MissingFileError: The file does not exist (the message says how to make one).
        ConfigError: The file is malformed.
    """
    path = Path(path)
    if not path.is_file():
        raise MissingFileError(source, key, str(path), HOW_TO_MAKE)
    raw = load(CalibrationFile, load_yaml_file(path), str(path))
    return Calibration(
        name=raw.name,
        base_T_camera=np.array(raw.base_T_camera, dtype=float),
        intrinsics=raw.intrinsics,
        distortion=raw.distortion,
        path=path,
    )


def check_crop_fits(intrinsics: Intrinsics, crop: CropConfig, source: str) -> None:
    """Raise :class:`ConfigError` unless the crop box lies inside the image."""
    u0, v0, w, h = crop.u0_px, crop.v0_px, crop.width_px, crop.height_px
    if u0 + w > intrinsics.width_px or v0 + h > intrinsics.height_px:
        raise ConfigError(
            source,
            "camera.crop",
            f"the {w}x{h} crop at ({u0}, {v0}) leaves the "
            f"{intrinsics.width_px}x{intrinsics.height_px} image",
        )
