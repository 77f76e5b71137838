"""The plan-check report: every check's verdict, the first failure raised as its typed error."""

from __future__ import annotations

import numpy as np
import pytest

from rtgrasp_robot.errors import CollisionError, TrajectoryLimitError, TrajectoryStartError, WorkspaceError
from rtgrasp_robot.geometry.transforms import make_transform, top_down_rotation
from rtgrasp_robot.planning.ik import solve_ik
from rtgrasp_robot.planning.plan_checker import PlanChecker
from rtgrasp_robot.planning.trajectory import JointTrajectory, plan_joint_motion
from rtgrasp_robot.planning.trajectory_checks import SafetyEnvelope
from rtgrasp_robot.robot.model import load_robot
from tests.conftest import HOME_Q_RAD

ENVELOPE = SafetyEnvelope(x_m=(0.15, 0.85), y_m=(-0.5, 0.5), z_m=(0.0, 0.8), table_z_m=0.0, table_clearance_m=0.005)


@pytest.fixture(scope="module", params=["panda", "fr3"])
def robot(request):
    return load_robot(request.param)


@pytest.fixture(scope="module")
def checker(robot):
    return PlanChecker(robot, ENVELOPE)


def reach(robot, x: float, y: float, z: float) -> np.ndarray:
    return solve_ik(robot, make_transform(top_down_rotation(0.2), [x, y, z]), HOME_Q_RAD).q_rad


def test_a_good_motion_passes_every_check(robot, checker) -> None:
    trajectory = plan_joint_motion(HOME_Q_RAD, reach(robot, 0.5, 0.1, 0.1), robot.limits.scaled(0.5), name="good")
    report = checker.check(trajectory, HOME_Q_RAD)
    assert report.ok and report.failures == []
    assert [r.name for r in report.results] == ["start", "limits", "collision", "workspace"]
    assert all(r.status == "passed" for r in report.results)
    report.raise_for_failure()
    assert "good" in str(report) and "ok" in str(report)


def test_each_failure_is_reported_and_the_first_is_raised(robot, checker) -> None:
    below = reach(robot, 0.5, 0.0, -0.02)
    trajectory = plan_joint_motion(HOME_Q_RAD, below, robot.limits.scaled(0.5), name="dive")
    elsewhere = HOME_Q_RAD + 0.01
    report = checker.check(trajectory, elsewhere)
    assert [r.status for r in report.results] == ["failed", "passed", "failed", "failed"]
    assert isinstance(report["start"].error, TrajectoryStartError)
    assert isinstance(report["collision"].error, CollisionError)
    assert isinstance(report["workspace"].error, WorkspaceError)
    with pytest.raises(TrajectoryStartError):
        report.raise_for_failure()
    assert "REFUSED" in str(report) and "table" in str(report)


def test_limits_are_checked_on_the_commanded_samples(robot, checker) -> None:
    fast = plan_joint_motion(HOME_Q_RAD, HOME_Q_RAD + 0.5, robot.limits.scaled(1.0))
    doubled = JointTrajectory("doubled", 0.001, fast.q_rad[::2], fast.dq_rad_s[::2], fast.ddq_rad_s2[::2])
    report = checker.check(doubled, HOME_Q_RAD)
    assert report["limits"].status == "failed"
    assert isinstance(report["limits"].error, TrajectoryLimitError)


def test_without_an_envelope_the_workspace_is_skipped_but_self_collision_is_checked(robot) -> None:
    report = PlanChecker(robot).check(plan_joint_motion(HOME_Q_RAD, reach(robot, 0.5, 0.0, -0.02), robot.limits.scaled(0.5)))
    assert report["start"].status == "skipped" and report["workspace"].status == "skipped"
    assert report["collision"].status == "passed"  # no table to hit
    with pytest.raises(KeyError, match="collision"):
        report["speed"]
