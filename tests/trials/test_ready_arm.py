"""Before every trial the arm goes home and opens: a trial that failed part-way leaves it anywhere."""

from __future__ import annotations

import numpy as np

from rtgrasp_robot.config.objects import load_objects
from rtgrasp_robot.planning.trajectory import plan_joint_motion
from rtgrasp_robot.trials.outcome import Status
from rtgrasp_robot.trials.journal import SessionDir
from rtgrasp_robot.trials.loop import TrialRunner, all_trials, build_workcell
from rtgrasp_robot.trials.operator import Operator


def test_a_trial_after_one_that_stopped_at_the_object_starts_from_home_with_open_fingers(tmp_path, screwdriver_objects):
    from rtgrasp_robot.config.workcell import load_workcell

    cell = build_workcell(load_workcell({}, "<test>"), "<test>")
    trial = all_trials(load_objects(screwdriver_objects))[0]
    home = np.array(cell.config.robot.home_q_rad)
    with cell.camera, cell.driver:
        # where a failed trial leaves it: lowered over the table, fingers closed
        away = home + np.array([0.3, 0.35, 0.0, 0.4, 0.0, -0.1, 0.0])
        cell.driver.execute(plan_joint_motion(home, away, cell.robot.limits.scaled(0.5), name="home->away"))
        cell.driver.gripper_move(0.0)
        at_capture = []
        capture = cell.camera.capture_crop

        def watched_capture(*args):
            at_capture.append((cell.driver.q_rad.copy(), cell.driver.gripper_width_m))
            return capture(*args)

        cell.camera.capture_crop = watched_capture
        session = SessionDir.create(tmp_path, "ready", {"workcell": {}})
        try:
            outcome = TrialRunner(cell, session, Operator(assume_yes=True)).run(trial)
        finally:
            del cell.camera.capture_crop
        assert outcome.status == Status.SUCCESS, (outcome.reason, outcome.detail)
        (q_rad, width_m), = at_capture
        assert np.abs(q_rad - home).max() < 1e-3, "the camera sees the table with the arm at home"
        assert width_m > cell.driver.max_width_m - 0.005, "and the fingers open"
