"""The ChArUco calibration board: its configuration, detection, pose and a printable image.

The board frame is OpenCV's: the origin is the board's top-left outer chessboard corner as the
printed board is seen from the front, x along the columns (to the right), y along the rows
(down), z into the board, away from a viewer in front of it. Units are metres.

OpenCV 4.6 changed how boards with an even number of rows are laid out. A board printed by an
older OpenCV or by a third-party generator that follows the old layout (e.g. calib.io) needs
``legacy_pattern: true``; a mismatch is silent (markers are found, no ChArUco corner is), so
:func:`detect_board` tries the other layout when that happens and says which one fits.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.errors import BoardNotFoundError
from rtgrasp_robot.geometry.transforms import make_transform

DICTIONARY_SIZES = {f"DICT_{bits}X{bits}_{n}": n for bits in (4, 5, 6, 7) for n in (50, 100, 250, 1000)} | {"DICT_ARUCO_ORIGINAL": 1024}
MIN_CORNERS = 6
MAX_DETECTION_REPROJECTION_PX = 3.0
LARGEST_PAGE_MM = (1189.0, 841.0)
"""The largest page a board is written on: A0, the largest common printer paper [mm]."""
PRINT_PX_PER_MM = 10
"""Printed boards are rasterised at 10 px/mm (254 dpi), so every square is a whole number of pixels."""
MM_PER_INCH = 25.4


@dataclass(frozen=True, kw_only=True)
class BoardConfig:
    """A ChArUco board: a chessboard with an ArUco marker in each white square."""

    squares_x: int = setting(7, help="squares along the board's width (columns)", ge=3, le=30)
    squares_y: int = setting(5, help="squares along the board's height (rows)", ge=3, le=30)
    square_m: float = setting(0.030, help="side of a chessboard square [m]", gt=0.004, le=0.3)
    marker_m: float = setting(0.022, help="side of an ArUco marker [m]", gt=0.002, le=0.3)
    dictionary: str = setting(
        "DICT_5X5_100",
        help="ArUco dictionary",
        pattern=lambda name: name in DICTIONARY_SIZES,
        pattern_help=f"choose one of: {', '.join(sorted(DICTIONARY_SIZES))}",
    )
    legacy_pattern: bool = setting(False, help="the pre-4.6 OpenCV layout (boards from old OpenCV or calib.io with an even row count)")

    def __post_init__(self) -> None:
        if self.marker_m >= self.square_m:
            raise ValueError(f"marker_m ({self.marker_m} m) must be smaller than square_m ({self.square_m} m)")
        if self.dictionary not in DICTIONARY_SIZES:
            raise ValueError(f"unknown dictionary {self.dictionary!r}; choose one of: {', '.join(sorted(DICTIONARY_SIZES))}")
        needed = self.squares_x * self.squares_y // 2
        if needed > DICTIONARY_SIZES[self.dictionary]:
            raise ValueError(
                f"a {self.squares_x}x{self.squares_y} board needs {needed} markers; {self.dictionary} has {DICTIONARY_SIZES[self.dictionary]}"
            )

    @property
    def width_m(self) -> float:
        """Width of the chessboard area [m]."""
        return self.squares_x * self.square_m

    @property
    def height_m(self) -> float:
        """Height of the chessboard area [m]."""
        return self.squares_y * self.square_m

    @property
    def centre_board_m(self) -> NDArray[np.float64]:
        """The board's centre in the board frame [m]."""
        return np.array([self.width_m / 2, self.height_m / 2, 0.0])

    @property
    def corner_count(self) -> int:
        """Number of inner chessboard corners (the ChArUco corners)."""
        return (self.squares_x - 1) * (self.squares_y - 1)

    def corners_board_m(self) -> NDArray[np.float64]:
        """The ChArUco corners in the board frame, (N, 3) [m], indexed by corner id."""
        return np.asarray(self.make().getChessboardCorners(), dtype=float).reshape(-1, 3)

    def make(self) -> Any:
        """The ``cv2.aruco.CharucoBoard``."""
        import cv2

        aruco = cv2.aruco
        dictionary = aruco.getPredefinedDictionary(getattr(aruco, self.dictionary))
        board = aruco.CharucoBoard((self.squares_x, self.squares_y), self.square_m, self.marker_m, dictionary)
        board.setLegacyPattern(self.legacy_pattern)
        return board

    def describe(self) -> str:
        """One line with the board's dimensions."""
        return (
            f"ChArUco {self.squares_x}x{self.squares_y} squares of {self.square_m * 1000:.1f} mm, "
            f"markers {self.marker_m * 1000:.1f} mm, {self.dictionary}, "
            f"{'legacy (pre-4.6) layout' if self.legacy_pattern else 'OpenCV >= 4.6 layout'}; "
            f"chessboard area {self.width_m * 1000:.1f} x {self.height_m * 1000:.1f} mm"
        )


@dataclass(frozen=True)
class BoardDetection:
    """The board found in one image.

    Attributes:
        ids: ChArUco corner ids, (N,).
        corners_px: Their image positions, (N, 2) [px].
        markers: Number of ArUco markers detected.
        camera_T_board: The board's pose from PnP [m].
        reprojection_px: RMS reprojection error of the corners under that pose [px].
    """

    ids: NDArray[np.int64]
    corners_px: NDArray[np.float64]
    markers: int
    camera_T_board: NDArray[np.float64]
    reprojection_px: float


def _charuco_corners(image_gray: NDArray[np.uint8], board: BoardConfig) -> tuple[NDArray, NDArray, int]:
    import cv2

    detector = cv2.aruco.CharucoDetector(board.make())
    corners, ids, _markers, marker_ids = detector.detectBoard(image_gray)
    markers = 0 if marker_ids is None else len(marker_ids)
    if corners is None or ids is None or len(ids) == 0:
        return np.zeros((0, 2)), np.zeros(0, dtype=np.int64), markers
    return np.asarray(corners, dtype=float).reshape(-1, 2), np.asarray(ids, dtype=np.int64).ravel(), markers


def project_points(
    camera_T_points: NDArray, points_m: NDArray, camera_matrix: NDArray, distortion: NDArray | tuple[float, ...]
) -> NDArray[np.float64]:
    """Project points with the pinhole model and OpenCV's (k1, k2, p1, p2, k3) distortion.

    Args:
        camera_T_points: Pose of the points' frame in the camera's optical frame [m].
        points_m: (N, 3) points [m].
        camera_matrix: 3x3 K [px].
        distortion: Five OpenCV coefficients.

    Returns:
        (N, 2) pixel positions [px].
    """
    p = np.asarray(points_m, dtype=float) @ camera_T_points[:3, :3].T + camera_T_points[:3, 3]
    x, y = p[:, 0] / p[:, 2], p[:, 1] / p[:, 2]
    k1, k2, p1, p2, k3 = (list(distortion) + [0.0] * 5)[:5]
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2**3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    K = camera_matrix
    return np.stack([K[0, 0] * xd + K[0, 1] * yd + K[0, 2], K[1, 1] * yd + K[1, 2]], axis=1)


def board_pose(
    ids: NDArray, corners_px: NDArray, board: BoardConfig, camera_matrix: NDArray, distortion: NDArray | tuple[float, ...]
) -> tuple[NDArray[np.float64], float]:
    """The board's pose from detected corners (planar PnP, then Levenberg-Marquardt).

    Returns:
        ``camera_T_board`` [m] and the RMS reprojection error [px].

    Raises:
        BoardNotFoundError: Fewer than :data:`MIN_CORNERS` corners, or all on one line.
    """
    import cv2

    ids = np.asarray(ids, dtype=np.int64).ravel()
    if len(ids) < MIN_CORNERS:
        raise BoardNotFoundError(0, len(ids), MIN_CORNERS, "Bring the whole board into view.")
    cv_board = board.make()
    if cv_board.checkCharucoCornersCollinear(ids.reshape(-1, 1).astype(np.int32)):
        raise BoardNotFoundError(0, len(ids), MIN_CORNERS, "The detected corners lie on one line; show more of the board.")
    object_m = board.corners_board_m()[ids]
    image_px = np.asarray(corners_px, dtype=float).reshape(-1, 1, 2)
    dist = np.asarray(distortion, dtype=float)
    K = np.asarray(camera_matrix, dtype=float)
    ok, rvec, tvec = cv2.solvePnP(object_m.reshape(-1, 1, 3), image_px, K, dist, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        raise BoardNotFoundError(0, len(ids), MIN_CORNERS, "PnP found no board pose for the detected corners.")
    rvec, tvec = cv2.solvePnPRefineLM(object_m.reshape(-1, 1, 3), image_px, K, dist, rvec, tvec)
    camera_T_board = make_transform(cv2.Rodrigues(rvec)[0], tvec.ravel())
    predicted = project_points(camera_T_board, object_m, K, dist)
    rms = float(np.sqrt(np.mean(np.sum((predicted - image_px.reshape(-1, 2)) ** 2, axis=1))))
    return camera_T_board, rms


def detect_board(
    image_rgb: NDArray[np.uint8],
    board: BoardConfig,
    camera_matrix: NDArray,
    distortion: NDArray | tuple[float, ...],
    *,
    min_corners: int = MIN_CORNERS,
) -> BoardDetection:
    """Find the board in an image and estimate its pose.

    Args:
        image_rgb: (H, W, 3) uint8 RGB (or (H, W) grey).
        board: The board that was printed.
        camera_matrix: 3x3 intrinsics K [px].
        distortion: OpenCV distortion coefficients.
        min_corners: The fewest ChArUco corners a usable view has.

    Returns:
        The detection.

    Raises:
        BoardNotFoundError: Too few corners; the message says what to change (including the
            ``legacy_pattern`` flag when the other layout would have matched).
    """
    import dataclasses

    import cv2

    image = np.asarray(image_rgb, dtype=np.uint8)  # 8-bit, as the signature says: no copy
    gray = np.asarray(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY), dtype=np.uint8) if image.ndim == 3 else image
    corners, ids, markers = _charuco_corners(gray, board)
    if len(ids) < min_corners:
        hint = "Bring the whole board into view, closer and less oblique, with even light."
        if markers >= 2:
            other = dataclasses.replace(board, legacy_pattern=not board.legacy_pattern)
            _, other_ids, _ = _charuco_corners(gray, other)
            if len(other_ids) >= min_corners:
                hint = (
                    f"The markers are there but the corners match the other layout: set "
                    f"legacy_pattern: {str(other.legacy_pattern).lower()} in the board configuration "
                    "(boards from OpenCV < 4.6 or calib.io with an even row count use the legacy layout)."
                )
            else:
                hint = (
                    f"{markers} markers but only {len(ids)} corners were found: bring more of the board into view, "
                    f"or check the board configuration ({board.describe()}) matches the printed board."
                )
        else:
            hint = "No board markers are visible: " + hint[0].lower() + hint[1:] + f" Expected: {board.describe()}."
        raise BoardNotFoundError(markers, len(ids), min_corners, hint)
    camera_T_board, rms = board_pose(ids, corners, board, camera_matrix, distortion)
    return BoardDetection(ids=ids, corners_px=corners, markers=markers, camera_T_board=camera_T_board, reprojection_px=rms)


def board_image(board: BoardConfig, px_per_square: int, *, margin_px: int = 0) -> NDArray[np.uint8]:
    """The board as a grey image, exactly ``px_per_square`` pixels per square.

    Args:
        board: The board.
        px_per_square: Pixels per chessboard square.
        margin_px: White margin around the chessboard area [px].

    Returns:
        (H, W) uint8 image.
    """
    size = (board.squares_x * px_per_square + 2 * margin_px, board.squares_y * px_per_square + 2 * margin_px)
    return np.asarray(board.make().generateImage(size, marginSize=margin_px, borderBits=1), dtype=np.uint8)


def write_printable(board: BoardConfig, out: Path) -> Path:
    """Write a printable board (PDF or PNG) at its exact size, with its dimensions and a scale bar.

    The page is A4 (landscape when the board is wider than tall) when the board fits with 10 mm
    margins, else the board's size plus the margins. It is rasterised at
    :data:`PRINT_PX_PER_MM`, and the file records that resolution, so printing "at actual size"
    (no fit-to-page) gives squares of exactly ``square_m``.

    Args:
        board: The board.
        out: ``.pdf`` or ``.png`` path.

    Returns:
        The path written.

    Raises:
        ValueError: The suffix is neither ``.pdf`` nor ``.png``, or the page would be larger than
            :data:`LARGEST_PAGE_MM` (no printer takes it, and its raster would need gigabytes).
    """
    from PIL import Image, ImageDraw, ImageFont

    from rtgrasp_robot.config.outputs import atomic_file

    suffix = out.suffix.lower()
    if suffix not in (".pdf", ".png"):
        raise ValueError(f"write the board as .pdf or .png, not {out.suffix!r}")
    square_mm = board.square_m * 1000
    px_per_square = square_mm * PRINT_PX_PER_MM
    if abs(px_per_square - round(px_per_square)) > 1e-6:
        raise ValueError(f"square_m must be a multiple of 0.1 mm to print exactly, got {square_mm} mm")
    board_w_mm, board_h_mm = board.width_m * 1000, board.height_m * 1000
    margin_mm, text_mm = 10.0, 22.0
    landscape = board_w_mm >= board_h_mm
    page_w_mm, page_h_mm = (297.0, 210.0) if landscape else (210.0, 297.0)
    if board_w_mm + 2 * margin_mm > page_w_mm or board_h_mm + 2 * margin_mm + text_mm > page_h_mm:
        page_w_mm, page_h_mm = board_w_mm + 2 * margin_mm, board_h_mm + 2 * margin_mm + text_mm
    if max(page_w_mm, page_h_mm) > max(LARGEST_PAGE_MM) or min(page_w_mm, page_h_mm) > min(LARGEST_PAGE_MM):
        raise ValueError(
            f"the board needs a {page_w_mm:.0f} x {page_h_mm:.0f} mm page, larger than A0 ({LARGEST_PAGE_MM[0]:.0f} x {LARGEST_PAGE_MM[1]:.0f} mm); "
            "choose fewer squares (handeye.board.squares_x/squares_y) or smaller ones (handeye.board.square_m)"
        )
    s = PRINT_PX_PER_MM
    page = Image.new("L", (int(round(page_w_mm * s)), int(round(page_h_mm * s))), 255)
    pattern = Image.fromarray(board_image(board, int(round(px_per_square))))
    x0 = int(round((page_w_mm - board_w_mm) / 2 * s))
    y0 = int(round(margin_mm * s))
    page.paste(pattern, (x0, y0))
    draw = ImageDraw.Draw(page)
    font = ImageFont.load_default(size=int(3.2 * s))
    ty = y0 + pattern.height + int(3 * s)
    draw.text((x0, ty), board.describe(), fill=0, font=font)
    draw.text(
        (x0, ty + int(4.5 * s)),
        "Print at 100 % / actual size (no fit to page). The bar below must measure 100.0 mm; measure a square and set square_m to what you measure.",
        fill=0,
        font=font,
    )
    bar_y = ty + int(10 * s)
    draw.rectangle([x0, bar_y, x0 + 100 * s - 1, bar_y + int(1.5 * s)], fill=0)
    for mm in range(0, 101, 10):
        draw.line(
            [x0 + mm * s - (1 if mm == 100 else 0), bar_y - int(1.5 * s), x0 + mm * s - (1 if mm == 100 else 0), bar_y], fill=0, width=2
        )
    dpi = s * MM_PER_INCH
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_file(out) as partial:
        if suffix == ".pdf":
            page.save(partial, "PDF", resolution=dpi)
        else:
            page.save(partial, "PNG", dpi=(dpi, dpi))
    return out
