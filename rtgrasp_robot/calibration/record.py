"""From a solved hand-eye problem to the calibration file ``run`` reads."""

from __future__ import annotations

import platform
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.calibration.solve import HandEyeResult, Solution
from rtgrasp_robot.geometry.board import BoardConfig
from rtgrasp_robot.geometry.calibration_file import (
    CropConfig,
    HandEyeRecord,
    Intrinsics,
    MethodRecord,
    RejectedRecord,
    ResidualSummary,
    SampleRecord,
    SoftwareRecord,
    write_calibration,
)


def _summary(solution: Solution) -> ResidualSummary:
    return ResidualSummary(
        translation_rms_mm=round(solution.translation_rms_mm, 3),
        translation_max_mm=round(solution.translation_max_mm, 3),
        rotation_rms_deg=round(solution.rotation_rms_deg, 4),
        rotation_max_deg=round(solution.rotation_max_deg, 4),
        reprojection_rms_px=round(solution.reprojection_rms_px, 3),
    )


def _matrix(T: NDArray) -> tuple[tuple[float, float, float, float], ...]:
    """A 4x4 transform's rows, to the nanometre and nanoradian."""
    return tuple((_nine(row[0]), _nine(row[1]), _nine(row[2]), _nine(row[3])) for row in np.asarray(T, dtype=float).reshape(4, 4))


def _nine(value: float) -> float:
    return float(f"{value:.9f}")


def software_versions() -> SoftwareRecord:
    """The versions that computed a calibration."""
    import cv2

    from rtgrasp_robot import __version__

    return SoftwareRecord(rtgrasp_robot=__version__, opencv=cv2.__version__, numpy=np.__version__, python=platform.python_version())


def hand_eye_record(
    result: HandEyeResult, board: BoardConfig, samples_dir: str, date: str, capture_q_rad: NDArray | None = None
) -> HandEyeRecord:
    """The ``hand_eye`` section of a calibration file."""
    best = result.best
    eye_to_hand = result.mount == "eye-to-hand"
    return HandEyeRecord(
        mount=result.mount,  # type: ignore[arg-type]  # the solver's mount is a str, one of the Mount literal's values
        method=best.method,
        date=date,
        samples_total=result.total,
        samples_used=len(result.used),
        samples_dir=samples_dir,
        board=board,
        residuals=_summary(best),
        methods=tuple(MethodRecord(c.method, _summary(c)) for c in result.candidates),
        per_sample=tuple(
            SampleRecord(r.index, round(r.translation_mm, 3), round(r.rotation_deg, 4), round(r.reprojection_px, 3)) for r in best.residuals
        ),
        rejected=tuple(RejectedRecord(i, reason) for i, reason in result.rejected),
        warnings=result.warnings,
        tcp_T_board=_matrix(best.other_T) if eye_to_hand else None,
        tcp_T_camera=None if eye_to_hand else _matrix(best.result_T),
        capture_q_rad=None if eye_to_hand or capture_q_rad is None else tuple(float(q) for q in capture_q_rad),
        software=software_versions(),
    )


def write_result(
    path: Path,
    *,
    name: str,
    result: HandEyeResult,
    board: BoardConfig,
    intrinsics: Intrinsics,
    distortion: tuple[float, ...],
    crop: CropConfig | None,
    samples_dir: str,
    date: str,
    base_T_tcp_capture: NDArray | None = None,
    capture_q_rad: NDArray | None = None,
) -> Path:
    """Write the calibration file for a result.

    Eye-to-hand, ``base_T_camera`` is the solution. Eye-in-hand, the camera moves with the arm;
    the file holds ``tcp_T_camera`` and the ``base_T_camera`` it gives at the capture
    configuration ``capture_q_rad`` (the home configuration, where ``run`` captures).

    Raises:
        ValueError: Eye-in-hand without ``base_T_tcp_capture``.
    """
    if result.mount == "eye-to-hand":
        base_T_camera = result.best.result_T
    else:
        if base_T_tcp_capture is None:
            raise ValueError("an eye-in-hand calibration needs the TCP pose at the capture configuration")
        base_T_camera = np.asarray(base_T_tcp_capture) @ result.best.result_T
    return write_calibration(
        path,
        name=name,
        base_T_camera=base_T_camera,
        intrinsics=intrinsics,
        distortion=distortion,
        crop=crop,
        hand_eye=hand_eye_record(result, board, samples_dir, date, capture_q_rad),
    )
