"""The mock driver: checks like libfranka, executes exactly, brakes within limits, grasps the scene."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from rtgrasp_robot.drivers.mock.mock_driver import MockDriver
from rtgrasp_robot.errors import (
    DriverNotConnectedError,
    MotionStoppedError,
    TrajectoryLimitError,
    TrajectoryRejectedError,
    TrajectoryStartError,
)
from rtgrasp_robot.geometry.transforms import make_transform, top_down_rotation
from rtgrasp_robot.objects.object_set import BoxPart, ObjectSpec, Placement
from rtgrasp_robot.planning.ik import solve_ik
from rtgrasp_robot.planning.trajectory import JointTrajectory, plan_joint_motion
from rtgrasp_robot.planning.trajectory_checks import derivatives
from rtgrasp_robot.robot.model import load_robot
from rtgrasp_robot.sim.kinematic import KinematicWorld
from tests.conftest import HOME_Q_RAD, five_placements

GOAL = HOME_Q_RAD + np.array([0.5, 0.2, -0.3, 0.4, 0.3, -0.2, 0.6])


@pytest.fixture
def robot():
    return load_robot("panda")


@pytest.fixture
def driver(robot):
    world = KinematicWorld(make_transform(np.eye(3), [0.5, 0.0, 0.0]))
    with MockDriver(robot, world, q_start_rad=HOME_Q_RAD) as d:
        yield d


def test_it_follows_a_checked_trajectory_exactly(driver, robot) -> None:
    trajectory = plan_joint_motion(HOME_Q_RAD, GOAL, robot.limits.scaled(0.5))
    record = driver.execute(trajectory)
    np.testing.assert_allclose(driver.q_rad, GOAL)
    np.testing.assert_allclose(record.q_rad, trajectory.q_rad)
    assert record.completed
    assert driver.robot_time_s == pytest.approx(trajectory.duration_s)


def test_it_refuses_a_trajectory_that_starts_elsewhere_and_does_not_move(driver, robot) -> None:
    trajectory = plan_joint_motion(GOAL, HOME_Q_RAD, robot.limits.scaled(0.5))
    with pytest.raises(TrajectoryStartError):
        driver.execute(trajectory)
    np.testing.assert_allclose(driver.q_rad, HOME_Q_RAD)


def test_it_refuses_a_trajectory_over_the_limits(driver, robot) -> None:
    fast = plan_joint_motion(HOME_Q_RAD, GOAL, robot.limits.scaled(1.0))
    twice_as_fast = JointTrajectory("too fast", 0.001, fast.q_rad[::2], fast.dq_rad_s[::2], fast.ddq_rad_s2[::2])
    with pytest.raises(TrajectoryLimitError) as info:
        driver.execute(twice_as_fast)
    assert info.value.limit in ("velocity", "acceleration", "jerk")
    np.testing.assert_allclose(driver.q_rad, HOME_Q_RAD)


def test_it_refuses_a_trajectory_not_sampled_at_1_khz(driver, robot) -> None:
    slow = plan_joint_motion(HOME_Q_RAD, GOAL, robot.limits.scaled(0.5), dt_s=0.002)
    with pytest.raises(TrajectoryRejectedError, match="1 kHz"):
        driver.execute(slow)


def test_commands_before_connect_are_refused(robot) -> None:
    driver = MockDriver(robot, None, q_start_rad=HOME_Q_RAD)
    with pytest.raises(DriverNotConnectedError, match="connect"):
        driver.gripper_move(0.04)


class FakeClock:
    """``time.monotonic`` and ``time.sleep`` on a clock that only sleeping advances."""

    def __init__(self) -> None:
        self.now_s = 100.0
        self.sleeps_s: list[float] = []

    def monotonic(self) -> float:
        return self.now_s

    def sleep(self, duration_s: float) -> None:
        self.sleeps_s.append(duration_s)
        self.now_s += duration_s


def test_time_scale_paces_execution(robot, monkeypatch) -> None:
    from rtgrasp_robot.drivers.mock import mock_driver

    clock = FakeClock()
    monkeypatch.setattr(mock_driver, "time", clock)
    trajectory = plan_joint_motion(HOME_Q_RAD, GOAL, robot.limits.scaled(0.5))
    with MockDriver(robot, None, q_start_rad=HOME_Q_RAD, time_scale=0.2) as driver:
        driver.execute(trajectory)
    assert sum(clock.sleeps_s) == pytest.approx(0.2 * trajectory.duration_s)
    assert len(clock.sleeps_s) >= trajectory.duration_s / mock_driver.PACE_CHUNK_S - 1, "paced through the motion, not in one wait"
    assert driver.robot_time_s == pytest.approx(trajectory.duration_s)


def test_a_stop_brakes_to_rest_within_the_limits(robot) -> None:
    trajectory = plan_joint_motion(HOME_Q_RAD, GOAL, robot.limits.scaled(1.0))
    with MockDriver(robot, None, q_start_rad=HOME_Q_RAD, time_scale=1.0) as driver:
        timer = threading.Timer(0.4 * trajectory.duration_s, driver.request_stop)
        timer.start()
        with pytest.raises(MotionStoppedError) as info:
            driver.execute(trajectory)
        timer.join()
        moving = driver._dq.copy()
        brake = driver.stop()
    assert 0 < info.value.time_s < trajectory.duration_s
    assert np.abs(moving).max() > 0.05
    assert brake is not None
    k = int(round(info.value.time_s / trajectory.dt_s))
    joined = np.vstack([trajectory.q_rad[: k + 1], brake.q_rad[1:]])
    dq, ddq, _ = derivatives(joined, 0.001)
    assert np.all(np.abs(dq) <= robot.limits.dq_max_rad_s * 1.001)
    assert np.all(np.abs(ddq) <= robot.limits.ddq_max_rad_s2 * 1.01)
    np.testing.assert_allclose(driver._dq, 0.0)


def box(width_m: float) -> ObjectSpec:
    return ObjectSpec(
        name="box",
        category="box",
        mass_kg=0.1,
        rgba=(1, 0, 0, 1),
        shape=(BoxPart(pos=(0.0, 0.0, 0.03), size=(0.1, width_m, 0.06)),),
        placements=five_placements(Placement(x=0.0, y=0.0, yaw=0.0)),
    )


def move_to_grasp(driver: MockDriver, robot, yaw: float = 0.0) -> None:
    target = make_transform(top_down_rotation(yaw), [0.5, 0.0, 0.04])
    pre = solve_ik(robot, target @ make_transform(np.eye(3), [0, 0, -0.1]), HOME_Q_RAD)
    q = solve_ik(robot, target, pre.q_rad).q_rad
    driver.execute(plan_joint_motion(HOME_Q_RAD, pre.q_rad, robot.limits.scaled(0.5)))
    driver.execute(plan_joint_motion(pre.q_rad, q, robot.limits.scaled(0.5)))


@pytest.mark.parametrize(("width_m", "held"), [(0.05, True), (0.07, True), (0.09, False)])
def test_the_fingers_close_on_the_scene_object(driver, robot, width_m: float, held: bool) -> None:
    driver.world.place(box(width_m), box(width_m).placements[0], robot.fk(HOME_Q_RAD), 0.08)
    move_to_grasp(driver, robot, yaw=math.pi / 2)  # closing along base y, across the box's width
    event = driver.gripper_grasp(0.0, 20.0)
    if held:
        assert driver.gripper_width_m == pytest.approx(width_m, abs=0.001)
        assert driver.world.scene.held
    else:
        assert driver.gripper_width_m == 0.0
        assert "wider" in driver.world.last_grasp_note
    assert event.end_time_s > event.start_time_s


def test_closing_on_air_ends_at_zero_width(driver, robot) -> None:
    move_to_grasp(driver, robot)
    event = driver.gripper_grasp(0.0, 20.0, epsilon_outer_m=0.08)
    assert event.width_m == 0.0
    assert event.success, "libfranka's grasp succeeds whenever the final width is within tolerance"


def test_it_runs_the_plan_check_and_refuses_a_collision_without_moving(robot) -> None:
    from rtgrasp_robot.errors import CollisionError
    from rtgrasp_robot.planning.plan_checker import PlanChecker
    from rtgrasp_robot.workcell.build_context import safety_envelope
    from rtgrasp_robot.workcell.schema import WorkcellConfig

    checker = PlanChecker(robot, safety_envelope(WorkcellConfig()))
    below = solve_ik(robot, make_transform(top_down_rotation(0.0), [0.5, 0.0, -0.02]), HOME_Q_RAD).q_rad
    with MockDriver(robot, None, q_start_rad=HOME_Q_RAD, plan_checker=checker) as driver:
        with pytest.raises(CollisionError) as info:
            driver.execute(plan_joint_motion(HOME_Q_RAD, below, robot.limits.scaled(0.5), name="dive"))
        np.testing.assert_allclose(driver.q_rad, HOME_Q_RAD)
        report = driver.last_report
    assert info.value.second == "table"
    assert [r.name for r in report.results] == ["start", "limits", "collision", "workspace"]
    assert [r.status for r in report.results] == ["passed", "passed", "failed", "failed"]
    assert not report.ok and report["collision"].error is info.value
