"""Labels and rectangles of logged trials: what a finished trial says about its executed grasp."""

from __future__ import annotations

import math
from pathlib import Path

import msgspec
import numpy as np
import pytest

from rtgrasp_robot.dataset.logged_trials import GraspLabel, LoggedTrial, executed_rect, grasp_label, load_trial
from rtgrasp_robot.dataset.sim_grasps import OPENING_M, PAD_WIDTH_M, RECT_MARGIN_M
from rtgrasp_robot.geometry.calibration_file import Intrinsics
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.outcome import Reason, Status
from rtgrasp_robot.record.trial_record import AttemptRecord, TrialRecord, record_from_mapping
from rtgrasp_robot.rgbd import CropView

F_PX = 600.0
DEPTH_M = 1.2
PREDICTION = {"x": 0.25, "y": 0.5, "theta_rad": 0.4, "text": ""}


def record(status: str, reason: str, width_m: float | None = 0.03, prediction: dict | None = PREDICTION) -> TrialRecord:
    """A journal line's record, read through the journal's own decoder."""
    return record_from_mapping(
        {
            "trial": "cup-1",
            "object": "cup",
            "category": "cup",
            "status": status,
            "reason": reason,
            "gripper_width_m": width_m,
            "prediction": prediction,
        }
    )


def trial(rec: TrialRecord) -> LoggedTrial:
    k = Intrinsics(width_px=400, height_px=400, fx_px=F_PX, fy_px=F_PX, cx_px=199.5, cy_px=199.5)
    crop = CropView(np.zeros((400, 400, 3), np.uint8), np.full((400, 400), DEPTH_M, np.float32), k, 0, 0)
    return LoggedTrial(Path("."), rec, crop, np.eye(4), "pick it up")


@pytest.mark.parametrize(
    ("status", "reason", "prediction", "label"),
    [
        ("success", "lifted", PREDICTION, GraspLabel.POSITIVE),
        ("failure", "missed", PREDICTION, GraspLabel.NEGATIVE),
        ("failure", "slipped", PREDICTION, GraspLabel.NEGATIVE),
        ("failure", "operator_rejected", PREDICTION, GraspLabel.NEGATIVE),
        ("failure", "collision", PREDICTION, GraspLabel.NONE),
        ("failure", "unreachable", PREDICTION, GraspLabel.NONE),
        ("failure", "no_grasp", None, GraspLabel.NONE),
    ],
)
def test_only_grasps_judged_on_the_object_are_labelled(status: str, reason: str, prediction: dict | None, label: GraspLabel) -> None:
    assert grasp_label(record(status, reason, prediction=prediction)) is label


def test_a_lifted_grasp_is_as_wide_as_what_it_held_and_a_failed_one_the_whole_opening() -> None:
    lifted = executed_rect(trial(record("success", "lifted", 0.03)))
    assert (lifted.x, lifted.y, lifted.theta_rad) == (100.0, 200.0, 0.4)
    assert lifted.w == pytest.approx((0.03 + 2 * RECT_MARGIN_M) * F_PX / DEPTH_M)
    assert lifted.h == pytest.approx(PAD_WIDTH_M * F_PX / DEPTH_M)
    wide = executed_rect(trial(record("success", "lifted", 0.075)))
    failed = executed_rect(trial(record("failure", "slipped", 0.0)))
    assert wide.w == failed.w == pytest.approx(OPENING_M * F_PX / DEPTH_M)
    with pytest.raises(ValueError, match="no_grasp"):
        executed_rect(trial(record("failure", "no_grasp", prediction=None)))


def test_a_trial_reads_back_as_it_was_logged(trial_sessions: tuple[Path, Path]) -> None:
    session = SessionDir.open(trial_sessions[0])
    first = session.journal.records()[0]
    logged = load_trial(session, first)
    assert logged.crop.color_rgb.shape == (400, 400, 3) and logged.crop.color_rgb.dtype == np.uint8
    assert logged.crop.depth_m.shape == (400, 400) and 0.5 < float(np.median(logged.crop.depth_m)) < 1.5
    assert logged.crop.intrinsics.width_px == 400 and logged.crop.intrinsics.fx_px > 0
    rotation = logged.base_T_camera[:3, :3]
    assert np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6)
    assert logged.instruction and logged.label is GraspLabel.NEGATIVE
    rect = executed_rect(logged)
    assert math.isclose(rect.x, first.prediction.x * 400) and rect.w > rect.h > 5


def test_a_trial_of_several_attempts_reads_back_with_its_last_attempts_crop(tmp_path: Path) -> None:
    from rtgrasp_robot.config.builtin import BUILTIN_CALIBRATION, builtin_file
    from rtgrasp_robot.geometry.calibration_file import load_calibration
    from rtgrasp_robot.record.trial_log import TrialLog

    k = Intrinsics(width_px=400, height_px=400, fx_px=F_PX, fy_px=F_PX, cx_px=199.5, cy_px=199.5)
    crops = [
        CropView(np.full((400, 400, 3), shade, np.uint8), np.full((400, 400), depth, np.float32), k, 0, 0)
        for shade, depth in ((10, 1.0), (200, 1.1))
    ]
    session = SessionDir.create(tmp_path, "attempts", {})
    log = TrialLog(session.rrd_path("cup-1"), "cup-1", session.name)
    log.camera(load_calibration(builtin_file(BUILTIN_CALIBRATION)), crops[0])
    for attempt, crop in enumerate(crops, start=1):
        log.attempt(attempt)
        log.capture(crop)
    log.close()
    attempts = tuple(AttemptRecord(k, Status.FAILURE, Reason.MISSED) for k in (1, 2))
    rec = msgspec.structs.replace(record("failure", "missed"), rrd="cup-1.rrd", attempts=attempts)
    logged = load_trial(session, rec)
    assert int(logged.crop.color_rgb[0, 0, 0]) == 200 and float(logged.crop.depth_m[0, 0]) == pytest.approx(1.1)
    one = load_trial(session, msgspec.structs.replace(rec, attempts=None))
    assert int(one.crop.color_rgb[0, 0, 0]) == 10, "a trial of one attempt reads its only crop, as before"
