"""Before every trial the arm goes home and opens: a trial that failed part-way leaves it anywhere."""

from __future__ import annotations

import re

import numpy as np

from rtgrasp_robot.objects.object_set import load_objects
from rtgrasp_robot.planning.trajectory import plan_joint_motion
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.outcome import Status
from rtgrasp_robot.trials.listing import all_trials
from rtgrasp_robot.trials.loop import TrialRunner
from rtgrasp_robot.trials.operator import Operator
from rtgrasp_robot.workcell.build import build_workcell


def test_a_trial_after_one_that_stopped_at_the_object_starts_from_home_with_open_fingers(tmp_path, screwdriver_objects):
    from rtgrasp_robot.workcell.schema import load_workcell

    cell = build_workcell(load_workcell({"predictor": {"type": "geometric"}}, "<test>"), "<test>")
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
        ((q_rad, width_m),) = at_capture
        assert np.abs(q_rad - home).max() < 1e-3, "the camera sees the table with the arm at home"
        assert width_m > cell.driver.max_width_m - 0.005, "and the fingers open"


def test_a_lift_refused_because_contact_pushed_the_arm_fails_the_trial_and_the_next_starts_from_home(tmp_path, screwdriver_objects):
    from rtgrasp_robot.workcell.schema import load_workcell

    cell = build_workcell(load_workcell({"predictor": {"type": "geometric"}}, "<test>"), "<test>")
    first, second = all_trials(load_objects(screwdriver_objects))[:2]
    home = np.array(cell.config.robot.home_q_rad)
    driver = cell.driver
    grasp, pushes = driver.gripper_grasp, []

    def grasp_that_pushes(*args, **kwargs):
        event = grasp(*args, **kwargs)
        if not pushes:  # the first trial's fingers push the wrist as they close, as on the red mug
            pushes.append(event)
            driver.deflect(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.17, 0.0]))
        return event

    at_capture = []
    capture = cell.camera.capture_crop  # what a trial's capture calls

    def watched_capture(*args):
        at_capture.append((driver.q_rad.copy(), driver.q_measured_rad.copy(), driver.gripper_width_m))
        return capture(*args)

    driver.gripper_grasp, cell.camera.capture_crop = grasp_that_pushes, watched_capture
    session = SessionDir.create(tmp_path, "pushed", {"workcell": {}})
    try:
        with cell.camera, driver:
            runner = TrialRunner(cell, session, Operator(assume_yes=True))
            failed, next_one = runner.run(first), runner.run(second)
    finally:
        del driver.gripper_grasp, cell.camera.capture_crop
    assert (failed.status, failed.reason) == (Status.FAILURE, "driver_error"), failed.detail
    refused, recovery = failed.detail.split("; recovery: ")
    assert refused == "trajectory does not start at the current state: joint 6 is off by 0.17 rad (tolerance 0.05 rad)"
    assert re.fullmatch(
        r"released \(fingers at 79\.\d mm\); the arm settled 0\.17 rad off its hold at joint 6; "
        r"recovered: the hold moved 0\.17 rad at joint 6 onto where the arm was pushed; retreated 100 mm up; went home",
        recovery,
    ), recovery
    assert driver.recoveries == 1
    assert next_one.status == Status.SUCCESS, (next_one.reason, next_one.detail)
    q_held, q_measured, width_m = at_capture[1]
    assert np.abs(q_held - home).max() < 1e-3 and np.abs(q_measured - home).max() < 1e-3, "the next trial starts from home"
    assert width_m > driver.max_width_m - 0.001

    from rtgrasp_robot.record import entities as E
    from rtgrasp_robot.record.reader import read_trial_log

    events = [v[0] for v in read_trial_log(session.rrd_path(first.trial_id)).values(E.EVENTS, "TextLog:text")]
    assert any(e.startswith("step failed: trajectory does not start") for e in events), events
    assert any(e.startswith("recovered: released") for e in events), events
