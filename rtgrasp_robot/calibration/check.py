"""``calibrate check``: does ``base_T_camera`` put what the camera sees where the robot can touch it?

The board lies flat on the table, printed side up. The camera finds it and ``base_T_camera``
carries its corners into the base frame. Two checks follow:

1. Before anything moves: the corners must lie at the table's height and the board must be
   level. A calibration written in the wrong direction (``camera_T_base`` stored as
   ``base_T_camera``) puts the board metres away or upside down; that is caught here, and the
   diagnosis says so when the inverted matrix fits the table.
2. The robot points its TCP, top-down, ``check_height_m`` above four corners near the board's
   outer edge, each motion planned and checked. The horizontal distance between the TCP and the
   real corner is the error: in simulation measured against the scene, on hardware typed in by
   the operator, who measures it with a ruler.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.calibration.collect import move_to
from rtgrasp_robot.errors import CalibrationCheckError
from rtgrasp_robot.geometry.board import BoardConfig, BoardDetection, detect_board
from rtgrasp_robot.geometry.transforms import invert, make_transform, top_down_rotation, transform_points

if TYPE_CHECKING:
    from rtgrasp_robot.workcell.cell import Workcell

MAX_LEVEL_TILT_DEG = 3.0


@dataclass(frozen=True)
class BoardOnTable:
    """Where a calibration puts a board that lies on the table.

    Attributes:
        height_error_mm: Mean height of its corners above the table top [mm].
        tilt_deg: Angle between its face normal and the vertical [deg].
        corners_base_m: Its detected corners in the base frame, (N, 3) [m].
    """

    height_error_mm: float
    tilt_deg: float
    corners_base_m: NDArray[np.float64]


def board_on_table(detection: BoardDetection, board: BoardConfig, base_T_camera: NDArray, table_z_m: float) -> BoardOnTable:
    """Carry a detected board into the base frame and compare it with the table."""
    base_T_board = np.asarray(base_T_camera) @ detection.camera_T_board
    corners = transform_points(base_T_board, board.corners_board_m()[detection.ids])
    # the board's z axis points into the board: down, for a board lying face up
    tilt = math.degrees(math.acos(float(np.clip(-base_T_board[2, 2], -1.0, 1.0))))
    return BoardOnTable(float((corners[:, 2].mean() - table_z_m) * 1000), tilt, corners)


def check_level(detection: BoardDetection, board: BoardConfig, base_T_camera: NDArray, table_z_m: float, limit_mm: float) -> BoardOnTable:
    """Check 1: the board lies at table height and level.

    Raises:
        CalibrationCheckError: It does not; the diagnosis names an inverted matrix when its inverse fits.
    """
    seen = board_on_table(detection, board, base_T_camera, table_z_m)
    height_limit_mm = max(2 * limit_mm, 10.0)
    if abs(seen.height_error_mm) <= height_limit_mm and seen.tilt_deg <= MAX_LEVEL_TILT_DEG:
        return seen
    inverted = board_on_table(detection, board, invert(base_T_camera), table_z_m)
    where = f"the board appears {seen.height_error_mm:+.0f} mm from the table top, tilted {seen.tilt_deg:.1f} deg"
    if abs(inverted.height_error_mm) <= height_limit_mm and inverted.tilt_deg <= MAX_LEVEL_TILT_DEG:
        diagnosis = (
            f"{where}, but with the matrix inverted it lies on the table ({inverted.height_error_mm:+.1f} mm, "
            f"{inverted.tilt_deg:.1f} deg): the file holds camera_T_base, not base_T_camera. Invert it "
            "(p_base = base_T_camera @ p_camera) or run 'rtgrasp-robot calibrate' again. The robot did not move"
        )
    else:
        diagnosis = (
            f"{where}. Check the board lies flat on the table, printed side up, that table.origin_m is the table "
            "top, and calibrate again. The robot did not move"
        )
    raise CalibrationCheckError(max(abs(seen.height_error_mm), 0.0), height_limit_mm, diagnosis)


def outer_corner_ids(detection: BoardDetection, board: BoardConfig, count: int = 4) -> list[int]:
    """Indices (into the detection) of the detected corners nearest the board's four outer corners."""
    points = board.corners_board_m()[detection.ids][:, :2]
    targets = [(0, 0), (board.width_m, 0), (board.width_m, board.height_m), (0, board.height_m)]
    chosen: list[int] = []
    for t in targets[:count]:
        order = np.argsort(np.linalg.norm(points - np.array(t), axis=1))
        chosen.append(int(next(k for k in order if int(k) not in chosen)))
    return chosen


@dataclass(frozen=True)
class CheckReport:
    """The result of ``calibrate check``.

    Attributes:
        level: Where the calibration puts the board (height and tilt).
        point_errors_mm: Horizontal TCP-to-corner distance at each pointed corner [mm].
        measured_by: ``"scene"`` (simulation ground truth) or ``"operator"``.
    """

    level: BoardOnTable
    point_errors_mm: tuple[float, ...]
    measured_by: str

    @property
    def max_error_mm(self) -> float:
        """The largest pointing error [mm]."""
        return max(self.point_errors_mm)


def run_check(
    cell: Workcell,
    board: BoardConfig,
    camera_matrix: NDArray,
    distortion: tuple[float, ...],
    *,
    height_m: float,
    limit_mm: float,
    measure: Callable[[int, NDArray], float],
    measured_by: str,
    report: Callable[[str], None] = lambda text: None,
) -> CheckReport:
    """Check the workcell's calibration against a board lying on the table.

    Args:
        cell: The connected workcell; its calibration is the one checked.
        board: The board on the table.
        camera_matrix: 3x3 K [px].
        distortion: Distortion coefficients.
        height_m: TCP height above the corners [m].
        limit_mm: The largest accepted error [mm].
        measure: Given a corner's index and the TCP pose above it, returns the horizontal error [mm].
        measured_by: Who measures, for the report.
        report: Receives a line per corner.

    Returns:
        The report.

    Raises:
        BoardNotFoundError: The camera does not see the board.
        CalibrationCheckError: The board is not at table height (nothing moved), or a pointing
            error exceeds ``limit_mm``.
    """
    from rtgrasp_robot.planning.ik import solve_ik
    from rtgrasp_robot.trials.recovery import go_home

    table_z = cell.config.table.origin_m[2]
    detection = detect_board(cell.camera.capture().color_rgb, board, camera_matrix, distortion)
    level = check_level(detection, board, cell.calibration.base_T_camera, table_z, limit_mm)
    report(f"board at {level.height_error_mm:+.1f} mm from the table top, tilted {level.tilt_deg:.2f} deg")
    errors = []
    home = np.array(cell.config.robot.home_q_rad)
    try:
        for n, k in enumerate(outer_corner_ids(detection, board)):
            corner = level.corners_base_m[k]
            target = make_transform(top_down_rotation(0.0), [corner[0], corner[1], table_z + height_m])
            solution = solve_ik(
                cell.robot, target, cell.driver.q_rad, target_name=f"above corner {int(detection.ids[k])}", extra_seeds=[home]
            )
            move_to(cell, solution.q_rad, f"check corner {n}")
            error = float(measure(int(detection.ids[k]), cell.robot.fk(cell.driver.q_rad)))
            report(f"corner {int(detection.ids[k])}: {error:.1f} mm")
            errors.append(error)
    finally:
        go_home(cell)
    result = CheckReport(level, tuple(errors), measured_by)
    if result.max_error_mm > limit_mm:
        raise CalibrationCheckError(
            result.max_error_mm,
            limit_mm,
            "The TCP misses the board corners: calibrate again (rtgrasp-robot calibrate), with the board rigidly mounted",
        )
    return result
