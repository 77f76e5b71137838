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
    crop: {u0_px: 440, v0_px: 165, width_px: 400, height_px: 400}   # optional: the workspace crop
    hand_eye: {...}         # optional: how base_T_camera was calibrated (written by `calibrate`)

The camera frame is OpenCV's optical frame: x right, y down, z forward out of the lens.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.config.loader import load, load_yaml_file, setting
from rtgrasp_robot.errors import ConfigError, MissingFileError
from rtgrasp_robot.geometry.board import BoardConfig

CALIBRATION_FORMAT = "rtgrasp-calibration/1"
DIRECTION = "p_base = base_T_camera @ p_camera"
"""The one direction ``base_T_camera`` is written in: it maps camera coordinates to base coordinates."""

HOW_TO_MAKE = (
    "Write one with 'rtgrasp-robot calibrate', or in the format of calibration/README.md ('rtgrasp-robot init DIR' "
    "copies it out), or set camera.calibration to an existing calibration."
)
HOW_TO_FIX = (
    "The calibration file is damaged: run 'rtgrasp-robot calibrate' again (the raw samples next to it can be "
    "re-solved with 'rtgrasp-robot calibrate solve'), or correct it by the format in calibration/README.md"
)


@dataclass(frozen=True, kw_only=True)
class CropConfig:
    """The crop box the predictor sees, in full-image pixels."""

    u0_px: int = setting(440, help="left column of the crop [px]", ge=0)
    v0_px: int = setting(165, help="top row of the crop [px]", ge=0)
    width_px: int = setting(400, help="crop width [px]", gt=0)
    height_px: int = setting(400, help="crop height [px]", gt=0)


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
        return np.array([[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px], [0.0, 0.0, 1.0]])

    def cropped(self, u0_px: int, v0_px: int, width_px: int, height_px: int) -> Intrinsics:
        """Intrinsics of a crop of this image: the principal point shifts by the crop origin."""
        return dataclasses.replace(
            self,
            width_px=width_px,
            height_px=height_px,
            cx_px=self.cx_px - u0_px,
            cy_px=self.cy_px - v0_px,
        )


Matrix4 = tuple[tuple[float, float, float, float], ...]


@dataclass(frozen=True)
class ResidualSummary:
    """Residual statistics over the samples a solution was computed from."""

    translation_rms_mm: float = setting(help="RMS board-centre residual [mm]")
    translation_max_mm: float = setting(help="largest board-centre residual [mm]")
    rotation_rms_deg: float = setting(help="RMS board-orientation residual [deg]")
    rotation_max_deg: float = setting(help="largest board-orientation residual [deg]")
    reprojection_rms_px: float = setting(help="RMS corner reprojection residual [px]")


@dataclass(frozen=True)
class MethodRecord:
    """One solver's residuals."""

    method: str = setting(help="OpenCV method (tsai, park, horaud, andreff, daniilidis, li, shah) or refined")
    residuals: ResidualSummary = setting()


@dataclass(frozen=True)
class SampleRecord:
    """One sample's residuals under the chosen solution."""

    sample: int = setting(help="sample number")
    translation_mm: float = setting(help="board-centre residual [mm]")
    rotation_deg: float = setting(help="board-orientation residual [deg]")
    reprojection_px: float = setting(help="corner reprojection residual [px]")


@dataclass(frozen=True)
class RejectedRecord:
    """A sample left out, and why."""

    sample: int = setting(help="sample number")
    reason: str = setting(help="why it was left out")


@dataclass(frozen=True)
class SoftwareRecord:
    """Versions of what computed the calibration."""

    rtgrasp_robot: str = setting(help="rtgrasp-robot version")
    opencv: str = setting(help="OpenCV version")
    numpy: str = setting(help="NumPy version")
    python: str = setting(help="Python version")


@dataclass(frozen=True)
class HandEyeRecord:
    """How ``base_T_camera`` was calibrated, as ``rtgrasp-robot calibrate`` writes it."""

    mount: Literal["eye-to-hand", "eye-in-hand"] = setting(help="camera fixed (eye-to-hand) or on the flange (eye-in-hand)")
    method: str = setting(help="the chosen solution")
    date: str = setting(help="when it was solved, ISO 8601 UTC")
    samples_total: int = setting(help="samples collected", ge=0)
    samples_used: int = setting(help="samples the solution is computed from", ge=0)
    samples_dir: str = setting(help="folder with the raw samples (images, corners, robot poses)")
    board: BoardConfig = setting()
    residuals: ResidualSummary = setting()
    methods: tuple[MethodRecord, ...] = setting(help="every solver, best first")
    per_sample: tuple[SampleRecord, ...] = setting(help="residuals of each used sample")
    rejected: tuple[RejectedRecord, ...] = setting((), help="samples left out")
    warnings: tuple[str, ...] = setting((), help="what to be careful about")
    tcp_T_board: Matrix4 | None = setting(None, help="eye-to-hand: where the board sits on the flange [m]", length=4)
    tcp_T_camera: Matrix4 | None = setting(None, help="eye-in-hand: where the camera sits on the flange [m]", length=4)
    capture_q_rad: tuple[float, ...] | None = setting(
        None, help="eye-in-hand: the joint configuration base_T_camera holds at [rad]", length=7
    )
    software: SoftwareRecord | None = setting(None)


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
    direction: str = setting(DIRECTION, help=f"must read {DIRECTION!r}: the matrix maps camera to base coordinates")
    crop: CropConfig | None = setting(None, help="the workspace crop, chosen with `calibrate crop`")
    hand_eye: HandEyeRecord | None = setting(None, help="how base_T_camera was calibrated")

    def __post_init__(self) -> None:
        if self.format != CALIBRATION_FORMAT:
            raise ValueError(f"format is {self.format!r}; this version reads {CALIBRATION_FORMAT!r}")
        if self.direction.replace(" ", "") != DIRECTION.replace(" ", ""):
            raise ValueError(
                f"direction is {self.direction!r}; files hold base_T_camera as {DIRECTION!r}. If the matrix is "
                "camera_T_base, invert it (rtgrasp-robot calibrate check finds out) and write the direction as stated"
            )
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
        crop: The workspace crop saved with it, if any.
        hand_eye: How it was calibrated, if ``calibrate`` wrote it.
    """

    name: str
    base_T_camera: NDArray[np.float64]
    intrinsics: Intrinsics
    distortion: tuple[float, ...]
    path: Path
    crop: CropConfig | None = None
    hand_eye: HandEyeRecord | None = None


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
    try:
        raw = load(CalibrationFile, load_yaml_file(path), str(path))
    except ConfigError as err:
        raise ConfigError(err.source, err.key, f"{err.problem}. {HOW_TO_FIX}") from None
    return Calibration(
        name=raw.name,
        base_T_camera=np.array(raw.base_T_camera, dtype=float),
        intrinsics=raw.intrinsics,
        distortion=raw.distortion,
        path=path,
        crop=raw.crop,
        hand_eye=raw.hand_eye,
    )


def check_crop_fits(intrinsics: Intrinsics, crop: CropConfig, source: str, key: str = "camera.crop") -> None:
    """Raise :class:`ConfigError` unless the crop box lies inside the image."""
    u0, v0, w, h = crop.u0_px, crop.v0_px, crop.width_px, crop.height_px
    if u0 + w > intrinsics.width_px or v0 + h > intrinsics.height_px:
        raise ConfigError(
            source,
            key,
            f"the {w}x{h} crop at ({u0}, {v0}) leaves the {intrinsics.width_px}x{intrinsics.height_px} image",
        )


def _rows(matrix: NDArray) -> list[list[float]]:
    return [[float(f"{v:.9f}") for v in row] for row in np.asarray(matrix, dtype=float)]


def write_calibration(
    path: Path,
    *,
    name: str,
    base_T_camera: NDArray,
    intrinsics: Intrinsics,
    distortion: tuple[float, ...],
    crop: CropConfig | None = None,
    hand_eye: HandEyeRecord | None = None,
) -> Path:
    """Write a calibration file that :func:`load_calibration` reads back.

    Args:
        path: Where to write (folders are created).
        name: The workcell's name.
        base_T_camera: Camera optical frame to robot base [m].
        intrinsics: The colour image's intrinsics.
        distortion: OpenCV distortion coefficients.
        crop: The workspace crop, if chosen.
        hand_eye: How ``base_T_camera`` was calibrated.

    Returns:
        The path.

    Raises:
        ValueError: ``base_T_camera`` is not rigid.
    """

    from rtgrasp_robot.config.loader import dump_yaml, to_plain

    record = CalibrationFile(
        format=CALIBRATION_FORMAT,
        name=name,
        base_T_camera=tuple((r[0], r[1], r[2], r[3]) for r in _rows(np.asarray(base_T_camera, dtype=float).reshape(4, 4))),
        intrinsics=intrinsics,
        distortion=tuple(float(d) for d in distortion),
        direction=DIRECTION,
        crop=crop,
        hand_eye=hand_eye,
    )
    doc = {k: v for k, v in to_plain(record).items() if v is not None}
    header = (
        "# Camera calibration (format: calibration/README.md).\n"
        "# base_T_camera maps points in the camera's optical frame (x right, y down, z out of the lens)\n"
        "# into the robot's base frame, in metres: p_base = base_T_camera @ p_camera.\n"
    )
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(header + dump_yaml(doc), encoding="utf-8")
    return path
