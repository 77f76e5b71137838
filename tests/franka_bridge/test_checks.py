"""The bridge's plan check agrees with the application's."""

from __future__ import annotations

import numpy as np
import pytest
from franka_bridge.checks import LIMITS_BY_MODEL, CheckFailed, check_trajectory
from franka_bridge.protocol import ErrorCode

from rtgrasp_robot.errors import TrajectoryRejectedError
from rtgrasp_robot.planning.trajectory import JointTrajectory, plan_joint_motion
from rtgrasp_robot.planning.trajectory_checks import check_limits
from rtgrasp_robot.robot.limits import FR3_LIMITS, PANDA_LIMITS
from tests.conftest import HOME_Q_RAD


@pytest.mark.parametrize("model, app_limits", [("fr3", FR3_LIMITS), ("panda", PANDA_LIMITS)])
def test_bridge_limits_are_the_applications(model, app_limits):
    bridge = LIMITS_BY_MODEL[model]
    for name in ("q_min_rad", "q_max_rad", "dq_max_rad_s", "ddq_max_rad_s2", "dddq_max_rad_s3"):
        np.testing.assert_array_equal(getattr(bridge, name), getattr(app_limits, name))


def _variants():
    good = plan_joint_motion(HOME_Q_RAD, HOME_Q_RAD + np.array([0.3, -0.2, 0.1, 0.2, 0.0, 0.1, -0.3]), FR3_LIMITS.scaled(0.5))
    q = good.q_rad
    yield "good", q, HOME_Q_RAD
    fast = q.copy()
    fast[len(q) // 2 :, 0] += 0.005
    yield "velocity step", fast, HOME_Q_RAD
    jerky = q.copy()
    jerky[len(q) // 2, 3] += 1e-4
    yield "jerk spike", jerky, HOME_Q_RAD
    beyond = q.copy()
    beyond[:, 5] += 3.0
    yield "position", beyond, beyond[0]
    yield "start offset", q, HOME_Q_RAD + np.array([0, 0.1, 0, 0, 0, 0, 0])
    nan = q.copy()
    nan[10, 2] = np.nan
    yield "non-finite", nan, HOME_Q_RAD


@pytest.mark.parametrize("label, q, measured", list(_variants()), ids=[v[0] for v in _variants()])
def test_bridge_and_application_checks_agree(label, q, measured):
    limits = LIMITS_BY_MODEL["fr3"]
    trajectory = JointTrajectory(label, 0.001, q, np.zeros_like(q), np.zeros_like(q))
    try:
        check_limits(trajectory, FR3_LIMITS, measured)
        app_refuses = False
    except (TrajectoryRejectedError, ValueError):
        app_refuses = True
    try:
        check_trajectory(q, 0.001, limits, measured)
        bridge_refuses = False
    except CheckFailed as error:
        bridge_refuses = True
        assert error.code in (ErrorCode.REJECTED_LIMIT, ErrorCode.REJECTED_START, ErrorCode.REJECTED_SHAPE)
    assert app_refuses == bridge_refuses == (label != "good")


def test_start_offset_is_reported_as_such():
    q = plan_joint_motion(HOME_Q_RAD, HOME_Q_RAD + 0.1, FR3_LIMITS.scaled(0.5)).q_rad
    with pytest.raises(CheckFailed, match="starts 0.1") as caught:
        check_trajectory(q, 0.001, LIMITS_BY_MODEL["fr3"], HOME_Q_RAD - np.array([0, 0, 0.1, 0, 0, 0, 0]))
    assert caught.value.code is ErrorCode.REJECTED_START
