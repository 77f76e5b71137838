"""Readying the arm from where a failed step left it: release, retreat up from the measured state, home."""

from __future__ import annotations

import numpy as np
import pytest

from rtgrasp_robot.drivers.mock.mock_driver import MockDriver
from rtgrasp_robot.errors import ArmNotHomeError, DriverError
from rtgrasp_robot.geometry.transforms import make_transform, top_down_rotation
from rtgrasp_robot.planning.ik import solve_ik
from rtgrasp_robot.planning.trajectory import plan_joint_motion
from rtgrasp_robot.robot.model import load_robot
from rtgrasp_robot.trials.recovery import HOME_NAME, RETREAT_NAME, ArmReadier
from rtgrasp_robot.workcell.build_context import safety_envelope
from rtgrasp_robot.workcell.schema import load_workcell

PUSH_RAD = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.17, 0.0])
"""What the issue saw: the hand closed on a mug pushed joint 6 by 0.17 rad."""


@pytest.fixture
def cell():
    """A mock arm lowered to a grasp over the table with the fingers closed, and its readier."""
    config = load_workcell({}, "<test>")
    robot = load_robot(config.robot.model)
    home = np.array(config.robot.home_q_rad)
    at_grasp = make_transform(top_down_rotation(0.3), [0.5, 0.05, 0.03])
    q_grasp = solve_ik(robot, at_grasp, home).q_rad
    with MockDriver(robot, None, q_start_rad=home) as driver:
        driver.execute(plan_joint_motion(home, q_grasp, robot.limits.scaled(0.5), name="home->grasp"))
        driver.gripper_grasp(0.0, 20.0)
        readier = ArmReadier(driver, robot, safety_envelope(config), tuple(home), config.motion.speed_scale, config.grasp.pregrasp_height_m)
        yield driver, readier, robot, home


def _tcp(robot, q) -> np.ndarray:
    return robot.fk(q)[:3, 3]


def test_fingers_that_held_what_pushed_the_arm_open_first_then_it_backs_straight_up_and_goes_home(cell):
    driver, readier, robot, home = cell
    driver.deflect(PUSH_RAD, until_opened=True)
    start_tcp = _tcp(robot, driver.q_rad)

    done = readier.ready()

    assert [r.name for r in done.records] == [RETREAT_NAME, HOME_NAME]
    assert len(done.gripper) == 1 and done.gripper[0].width_m == driver.max_width_m
    assert done.gripper[0].end_time_s <= done.records[0].robot_time_s[0], "released before any motion"
    retreat = np.array([_tcp(robot, q) for q in done.records[0].q_rad[::50]])
    assert retreat[-1][2] - start_tcp[2] == pytest.approx(readier.retreat_m, abs=1e-3), "up by the pre-grasp height"
    assert np.abs(retreat[:, :2] - start_tcp[:2]).max() < 0.005, "straight up"
    np.testing.assert_allclose(driver.q_rad, home, atol=1e-9)
    assert driver.recoveries == 0, "the release ended the push: nothing to recover"
    assert done.steps[0].startswith("released") and done.steps[-1] == "went home", done.steps


def test_an_arm_still_pushed_after_the_release_is_recovered_and_retreats_from_where_it_is(cell):
    driver, readier, robot, home = cell
    driver.deflect(PUSH_RAD)  # the hand presses on something the fingers do not hold
    pushed_q = driver.q_measured_rad

    done = readier.ready()

    assert driver.recoveries == 1
    assert "the arm settled 0.17 rad off its hold at joint 6" in done.steps
    assert "recovered: the hold moved 0.17 rad at joint 6 onto where the arm was pushed" in done.steps
    retreat = done.records[0]
    assert retreat.name == RETREAT_NAME
    np.testing.assert_allclose(retreat.q_rad[0], pushed_q, atol=1e-12, err_msg="planned from the measured state")
    assert _tcp(robot, retreat.q_rad[-1])[2] - _tcp(robot, pushed_q)[2] == pytest.approx(readier.retreat_m, abs=1e-3)
    np.testing.assert_allclose(driver.q_rad, home, atol=1e-9)


def test_a_reflex_the_robot_reports_is_cleared_before_the_arm_moves(cell):
    driver, readier, _robot, home = cell
    driver.deflect(np.zeros(7), fault="libfranka: Motion aborted by reflex! ['cartesian_reflex']")

    done = readier.ready()

    assert driver.recoveries == 1 and driver.fault is None
    assert done.steps[1] == "the robot reported: libfranka: Motion aborted by reflex! ['cartesian_reflex']", done.steps
    assert done.steps[2] == "recovered: the arm was where it was held"
    np.testing.assert_allclose(driver.q_rad, home, atol=1e-9)


def test_a_step_that_fails_is_retried_once_after_a_recovery(cell, monkeypatch):
    driver, readier, _robot, home = cell
    execute, failures = driver.execute, []

    def reflex_once(trajectory):
        if not failures:
            failures.append(trajectory.name)
            raise DriverError(f"the robot failed '{trajectory.name}': ControlException: joint_reflex")
        return execute(trajectory)

    monkeypatch.setattr(driver, "execute", reflex_once)
    done = readier.ready()

    assert failures == [RETREAT_NAME]
    assert driver.recoveries == 1
    assert any(s.startswith("the retreat up failed (the robot failed 'recovery: retreat up'") for s in done.steps), done.steps
    assert [r.name for r in done.records] == [RETREAT_NAME, HOME_NAME]
    np.testing.assert_allclose(driver.q_rad, home, atol=1e-9)


def test_an_arm_that_cannot_be_unpushed_stops_with_the_joint_the_offset_and_what_was_tried(cell, monkeypatch):
    driver, readier, _robot, home = cell
    driver.deflect(PUSH_RAD)

    def refused():
        raise DriverError("bridge error READ_ONLY: automatic error recovery is disabled in this bridge's config (--allow-recovery)")

    monkeypatch.setattr(driver, "recover", refused)
    held = driver.q_rad
    with pytest.raises(ArmNotHomeError) as caught:
        readier.ready()

    err = caught.value
    offsets = np.abs(driver.q_measured_rad - home)
    assert err.joint == int(np.argmax(offsets)) + 1 and err.offset_rad == pytest.approx(offsets.max())
    message = str(err)
    assert f"joint {err.joint} is {err.offset_rad:.4g} rad from home" in message
    assert "released" in message and "recovery failed (bridge error READ_ONLY" in message
    assert "the retreat up failed (the arm is 0.17 rad off its hold at joint 6; no motion can start from there), again" in message
    np.testing.assert_allclose(driver.q_rad, held, err_msg="nothing moved: no motion could start")


def test_an_arm_at_home_and_open_is_left_alone(cell):
    _driver, readier, _robot, _home = cell
    readier.ready()
    done = readier.ready()
    assert done.steps == [] and done.records == [] and done.gripper == []
    assert done.summary() == "the arm was home and open"


def test_calibrations_way_home_keeps_the_fingers_closed_on_what_they_hold(cell):
    """go_home is only the last step of the readying: the fingers may hold the calibration board."""
    driver, readier, _robot, home = cell
    closed_m = driver.gripper_width_m

    record = readier.go_home()

    assert record is not None and record.name == "current->home"
    np.testing.assert_allclose(driver.q_rad, home, atol=1e-9)
    assert driver.gripper_width_m == closed_m, "no release"
    assert readier.go_home() is None, "at home it runs nothing"
