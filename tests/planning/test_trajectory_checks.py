"""Trajectory checks: each limit is caught with joint, limit and time; good plans pass."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rtgrasp_robot.errors import TrajectoryLimitError, TrajectoryStartError, WorkspaceError
from rtgrasp_robot.planning.trajectory import JointTrajectory, plan_joint_motion
from rtgrasp_robot.planning.trajectory_checks import SafetyEnvelope, check_limits, check_workspace, derivatives
from rtgrasp_robot.robot import FR3_LIMITS, PANDA_LIMITS
from rtgrasp_robot.robot.model import load_robot
from tests.conftest import HOME_Q_RAD

GOAL = HOME_Q_RAD + np.array([0.6, 0.3, -0.4, 0.5, 0.7, -0.4, 1.2])
ENVELOPE = SafetyEnvelope(x_m=(0.15, 0.85), y_m=(-0.5, 0.5), z_m=(0.0, 0.8), table_z_m=0.0, table_clearance_m=0.005)


def trajectory_from(q: np.ndarray, dt_s: float = 0.001) -> JointTrajectory:
    zeros = np.zeros_like(q)
    return JointTrajectory("test", dt_s, q, zeros, zeros)


@pytest.mark.parametrize("limits", [PANDA_LIMITS, FR3_LIMITS], ids=["panda", "fr3"])
@pytest.mark.parametrize("scale", [0.2, 0.5, 1.0])
def test_ruckig_plans_pass_at_every_speed(limits, scale) -> None:
    trajectory = plan_joint_motion(HOME_Q_RAD, GOAL, limits.scaled(scale))
    check_limits(trajectory, limits, HOME_Q_RAD)
    dq, _ddq, dddq = derivatives(trajectory.q_rad, trajectory.dt_s)
    peak = np.max(np.abs(dq) / limits.dq_max_rad_s)
    assert peak == pytest.approx(scale, rel=0.02) or peak < scale
    assert np.max(np.abs(dddq) / limits.dddq_max_rad_s3) <= scale * (1 + 1e-6)
    np.testing.assert_allclose(trajectory.goal_rad, GOAL)


def test_a_position_beyond_the_limit_is_caught() -> None:
    q = np.tile(HOME_Q_RAD, (3000, 1))
    q[:, 3] = np.linspace(HOME_Q_RAD[3], PANDA_LIMITS.q_max_rad[3] + 0.3, 3000)
    with pytest.raises(TrajectoryLimitError) as info:
        check_limits(trajectory_from(q), _rates_unlimited())
    err = info.value
    assert (err.joint, err.limit) == (4, "position")
    assert err.time_s > 0


def _rates_unlimited() -> object:
    from dataclasses import replace

    big = np.full(7, 1e12)
    return replace(PANDA_LIMITS, dq_max_rad_s=big, ddq_max_rad_s2=big, dddq_max_rad_s3=big)


@pytest.mark.parametrize(
    ("limit", "scale_index"),
    [("velocity", 0), ("acceleration", 1), ("jerk", 2)],
)
def test_each_rate_limit_is_caught(limit: str, scale_index: int) -> None:
    from dataclasses import replace

    trajectory = plan_joint_motion(HOME_Q_RAD, GOAL, PANDA_LIMITS.scaled(1.0))
    tighter = [PANDA_LIMITS.dq_max_rad_s, PANDA_LIMITS.ddq_max_rad_s2, PANDA_LIMITS.dddq_max_rad_s3]
    tighter = [t * (0.5 if i == scale_index else 10.0) for i, t in enumerate(tighter)]
    limits = replace(PANDA_LIMITS, dq_max_rad_s=tighter[0], ddq_max_rad_s2=tighter[1], dddq_max_rad_s3=tighter[2])
    with pytest.raises(TrajectoryLimitError) as info:
        check_limits(trajectory, limits, HOME_Q_RAD)
    err = info.value
    assert err.limit == limit
    assert 1 <= err.joint <= 7
    assert abs(err.value) > err.bound
    assert 0.0 <= err.time_s <= trajectory.duration_s
    assert f"joint {err.joint}" in str(err) and limit in str(err)


def test_a_jump_at_the_start_is_a_velocity_violation() -> None:
    q = np.tile(HOME_Q_RAD, (100, 1))
    q[1:, 0] += 0.01
    with pytest.raises(TrajectoryLimitError) as info:
        check_limits(trajectory_from(q), PANDA_LIMITS, HOME_Q_RAD)
    assert (info.value.joint, info.value.limit) == (1, "velocity")


def test_a_trajectory_that_stops_abruptly_is_refused() -> None:
    full = plan_joint_motion(HOME_Q_RAD, GOAL, PANDA_LIMITS.scaled(1.0))
    cut = trajectory_from(full.q_rad[: len(full.q_rad) // 2])
    with pytest.raises(TrajectoryLimitError):
        check_limits(cut, PANDA_LIMITS, HOME_Q_RAD)


def test_it_must_start_at_the_current_state() -> None:
    trajectory = plan_joint_motion(HOME_Q_RAD, GOAL, PANDA_LIMITS.scaled(0.5))
    elsewhere = HOME_Q_RAD.copy()
    elsewhere[5] += 0.01
    with pytest.raises(TrajectoryStartError) as info:
        check_limits(trajectory, PANDA_LIMITS, elsewhere)
    assert info.value.joint == 6


def test_non_finite_samples_are_refused() -> None:
    q = np.tile(HOME_Q_RAD, (10, 1))
    q[5, 2] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        check_limits(trajectory_from(q), PANDA_LIMITS)


def test_workspace_refuses_a_dive_into_the_table() -> None:
    robot = load_robot("panda")
    low = HOME_Q_RAD + np.array([0.0, 1.7, 0.0, 0.5, 0.0, 0.2, 0.0])
    assert robot.fk(low)[2, 3] < 0.0
    trajectory = plan_joint_motion(HOME_Q_RAD, low, PANDA_LIMITS.scaled(0.5))
    with pytest.raises(WorkspaceError) as info:
        check_workspace(trajectory, robot, ENVELOPE)
    assert info.value.position_m[2] < ENVELOPE.table_clearance_m
    assert 0 < info.value.time_s <= trajectory.duration_s


def test_workspace_accepts_a_motion_inside_the_box() -> None:
    robot = load_robot("panda")
    trajectory = plan_joint_motion(HOME_Q_RAD, HOME_Q_RAD + np.array([0.3, 0.1, 0.0, 0.1, 0.0, 0.0, 0.5]), PANDA_LIMITS.scaled(0.5))
    check_workspace(trajectory, robot, ENVELOPE)


def test_workspace_names_the_first_sample_in_time_that_breaks_the_envelope() -> None:
    robot = load_robot("panda")
    low = HOME_Q_RAD + np.array([0.0, 1.7, 0.0, 0.5, 0.0, 0.2, 0.0])
    trajectory = plan_joint_motion(HOME_Q_RAD, low, PANDA_LIMITS.scaled(0.5))
    floor = ENVELOPE.table_z_m + ENVELOPE.table_clearance_m
    first = next(
        k for k in range(0, len(trajectory.q_rad), 10) if min(p[2] for p in robot.frame_positions(trajectory.q_rad[k]).values()) < floor
    )
    with pytest.raises(WorkspaceError) as info:
        check_workspace(trajectory, robot, ENVELOPE)
    assert info.value.time_s == pytest.approx(first * trajectory.dt_s)
    below = [name for name, p in robot.frame_positions(trajectory.q_rad[first]).items() if p[2] < floor]
    assert info.value.frame == below[0]  # the first of the checked frames, in their order


def test_workspace_refuses_a_tcp_outside_the_box_at_the_last_sample_only() -> None:
    robot = load_robot("panda")
    goal = HOME_Q_RAD + np.array([0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    trajectory = plan_joint_motion(HOME_Q_RAD, goal, PANDA_LIMITS.scaled(0.5))
    y_end = robot.fk(goal)[1, 3]
    y_before = max(robot.fk(q)[1, 3] for q in trajectory.q_rad[:-1])
    assert y_end > y_before  # the TCP goes furthest in +y at the end
    box = dataclasses.replace(ENVELOPE, y_m=(ENVELOPE.y_m[0], (y_end + y_before) / 2))
    with pytest.raises(WorkspaceError) as info:
        check_workspace(trajectory, robot, box)
    assert info.value.frame == robot.tcp_frame and info.value.time_s == pytest.approx(trajectory.duration_s)


@pytest.mark.parametrize("name", ["panda", "fr3"])
def test_tcp_poses_and_frame_positions_are_the_models_own_numbers(name: str) -> None:
    from rtgrasp_robot.planning.trajectory_checks import _pinocchio_frame_positions, _z_chain, frame_positions_m, tcp_poses

    robot = load_robot(name)
    rng = np.random.default_rng(1)
    q = rng.uniform(robot.limits.q_min_rad, robot.limits.q_max_rad, (40, 7))
    assert np.array_equal(tcp_poses(robot, q), np.array([robot.fk(x) for x in q]))
    expected = np.array([list(robot.frame_positions(x).values()) for x in q])
    assert _z_chain(robot) is not None  # posed in numpy, down the chain
    np.testing.assert_allclose(frame_positions_m(robot, q), expected, rtol=0, atol=1e-12)
    assert np.array_equal(_pinocchio_frame_positions(robot, q), expected)
