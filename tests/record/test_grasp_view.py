"""A trial's crop, drawn grasp and outcome, read back from the ``.rrd`` files of a real session."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from franka_bridge.facts import FRANKA_HAND

from rtgrasp_robot.dataset.logged_trials import _crop
from rtgrasp_robot.errors import TrialLogError
from rtgrasp_robot.geometry.deprojection import robust_depth_m
from rtgrasp_robot.record.grasp_view import grasp_view
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.reader import read_trial_log
from rtgrasp_robot.record.trial_log import OPENING_DEPTH_WINDOW_PX, TrialLog
from rtgrasp_robot.record.trial_record import TrialRecord

CENTRE_ATOL_PX = 0.01


def journal(session: Path) -> dict[str, TrialRecord]:
    """The session's journal records by trial id (the last one of each)."""
    return {r.trial: r for r in SessionDir.open(session).journal.records()}


def test_a_trial_s_crop_grasp_and_outcome_come_back_as_run_logged_them(trial_sessions) -> None:
    scissors, _ = trial_sessions
    records = journal(scissors)
    for trial_id in ("scissors-1", "scissors-2"):
        readout = read_trial_log(scissors / f"{trial_id}.rrd")
        view = grasp_view(readout)
        record = records[trial_id]
        assert (view.trial_id, view.object_name, view.status, view.reason) == (trial_id, "scissors", record.status, record.reason)
        crop, _ = _crop(readout, scissors / f"{trial_id}.rrd")
        assert view.crop_rgb.shape == crop.color_rgb.shape and np.array_equal(view.crop_rgb, crop.color_rgb)
        h, w = view.crop_rgb.shape[:2]
        p = record.prediction
        assert view.jaws.centre_px == pytest.approx((p.x * w, p.y * h), abs=CENTRE_ATOL_PX)
        assert view.text == p.text and view.text
        # the jaws are drawn as far apart as the hand opens, at the depth of the grasp centre
        (a0, a1), (b0, b1) = view.jaws.jaw_a_px, view.jaws.jaw_b_px
        opening_px = math.dist(np.mean([a0, a1], axis=0), np.mean([b0, b1], axis=0))
        z_m = robust_depth_m(crop.depth_m, p.x * w, p.y * h, OPENING_DEPTH_WINDOW_PX)
        assert opening_px == pytest.approx(FRANKA_HAND.max_width_m * crop.intrinsics.fx_px / z_m, rel=1e-3)
        # the closing axis runs at the predicted angle (counter-clockwise on screen)
        axis = np.mean([b0, b1], axis=0) - np.mean([a0, a1], axis=0)
        assert math.atan2(-axis[1], axis[0]) == pytest.approx(p.theta_rad, abs=1e-4)


def test_a_trial_without_a_grasp_has_its_crop_and_no_jaws(trial_sessions) -> None:
    _, red_mug = trial_sessions
    view = grasp_view(read_trial_log(red_mug / "red_mug-1.rrd"))
    assert view.crop_rgb is not None and view.jaws is None
    assert view.status == "failure" and view.reason == journal(red_mug)["red_mug-1"].reason


def test_a_log_ended_before_the_capture_has_no_crop(tmp_path: Path) -> None:
    log = TrialLog(tmp_path / "thing-1.rrd", "thing-1", "test")
    log.phase("started")
    log.close()
    view = grasp_view(read_trial_log(tmp_path / "thing-1.rrd"))
    assert view.crop_rgb is None and view.jaws is None and view.status is None and view.text == ""


def test_a_drawing_that_is_not_a_grasp_is_refused(tmp_path: Path) -> None:
    import rerun as rr

    from rtgrasp_robot.record import entities as E

    log = TrialLog(tmp_path / "thing-1.rrd", "thing-1", "test")
    log.rec.log(E.CROP_GRASP, rr.LineStrips2D([[[0, 0], [1, 1]]]))
    log.close()
    with pytest.raises(TrialLogError, match="not two finger bars and a closing axis"):
        grasp_view(read_trial_log(tmp_path / "thing-1.rrd"))
