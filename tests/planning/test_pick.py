"""The pick plan: checked, continuous motions through pre-grasp, grasp and lift."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtgrasp_robot.errors import UnreachableError, WorkspaceError
from rtgrasp_robot.geometry.deprojection import GraspTarget
from rtgrasp_robot.geometry.transforms import make_transform, top_down_rotation, wrap_half_pi
from rtgrasp_robot.planning.pick import GripperStep, PickSettings, StepRole, WaitStep, plan_pick
from rtgrasp_robot.planning.trajectory_checks import SafetyEnvelope, check_limits
from rtgrasp_robot.robot.model import load_robot
from tests.conftest import HOME_Q_RAD

ENVELOPE = SafetyEnvelope(x_m=(0.15, 0.85), y_m=(-0.5, 0.5), z_m=(0.0, 0.8), table_z_m=0.0, table_clearance_m=0.005)


def target_at(x: float, y: float, z: float, yaw: float) -> GraspTarget:
    return GraspTarget(make_transform(top_down_rotation(yaw), [x, y, z]), np.array([x, y, z + 0.02]), yaw, 0.8, 200.0, 200.0)


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def test_the_sequence_is_home_pregrasp_grasp_close_lift_hold_home_open(panda) -> None:
    plan = plan_pick(panda, target_at(0.5, 0.1, 0.03, 0.4), HOME_Q_RAD, HOME_Q_RAD, ENVELOPE, PickSettings(hold_s=1.0))
    kinds = [s.action if isinstance(s, GripperStep) else type(s).__name__ for s in plan.steps]
    assert kinds == ["MoveStep", "MoveStep", "grasp", "MoveStep", "WaitStep", "MoveStep", "open"]
    assert [s.role for s in plan.steps] == [
        StepRole.APPROACH,
        StepRole.APPROACH,
        StepRole.GRASP,
        StepRole.LIFT,
        StepRole.LIFT,
        StepRole.HOME,
        StepRole.HOME,
    ]
    assert next(s for s in plan.steps if isinstance(s, WaitStep)).duration_s == 1.0
    names = [t.name for t in plan.trajectories]
    assert names == ["start->pregrasp", "pregrasp->grasp", "grasp->lift", "lift->home"]
    for before, after in zip(plan.trajectories, plan.trajectories[1:]):
        np.testing.assert_allclose(before.goal_rad, after.start_rad)
    for trajectory in plan.trajectories:
        check_limits(trajectory, panda.limits, trajectory.start_rad)
    np.testing.assert_allclose(plan.trajectories[-1].goal_rad, HOME_Q_RAD)
    grasp_tcp = panda.fk(plan.waypoints_q_rad["grasp"])
    np.testing.assert_allclose(grasp_tcp[:3, 3], [0.5, 0.1, 0.03], atol=2e-4)
    assert panda.fk(plan.waypoints_q_rad["pregrasp"])[2, 3] == pytest.approx(0.13, abs=2e-4)
    assert panda.fk(plan.waypoints_q_rad["lift"])[2, 3] == pytest.approx(0.18, abs=2e-4)
    grasp_step = next(s for s in plan.steps if isinstance(s, GripperStep) and s.action == "grasp")
    assert grasp_step.force_n == PickSettings().grasp_force_n


@pytest.mark.parametrize("yaw", [-3.0, -1.5, 0.0, 1.5, 3.0])
def test_either_symmetric_yaw_is_used_and_the_wrist_stays_in_range(panda, yaw: float) -> None:
    plan = plan_pick(panda, target_at(0.45, -0.1, 0.05, yaw), HOME_Q_RAD, HOME_Q_RAD, ENVELOPE, PickSettings())
    assert abs(wrap_half_pi(plan.yaw_rad - yaw)) < 1e-9
    q7 = [plan.waypoints_q_rad[k][6] for k in ("pregrasp", "grasp", "lift")]
    assert max(abs(q) for q in q7) < panda.limits.q_max_rad[6] - 0.02
    assert max(q7) - min(q7) < 0.5  # no wrist flip (a flip is about pi)


def test_an_unreachable_grasp_is_a_typed_error(panda) -> None:
    with pytest.raises(UnreachableError):
        plan_pick(panda, target_at(1.3, 0.0, 0.05, 0.0), HOME_Q_RAD, HOME_Q_RAD, ENVELOPE, PickSettings())


def test_a_grasp_outside_the_workspace_box_is_refused(panda) -> None:
    narrow = SafetyEnvelope(x_m=(0.15, 0.45), y_m=(-0.5, 0.5), z_m=(0.0, 0.8), table_z_m=0.0, table_clearance_m=0.005)
    with pytest.raises(WorkspaceError):
        plan_pick(panda, target_at(0.6, 0.0, 0.05, 0.0), HOME_Q_RAD, HOME_Q_RAD, narrow, PickSettings())


# ---------------------------------------------------------------- straight, limit-exact, collision-free


@pytest.fixture(scope="module", params=["panda", "fr3"])
def robot(request):
    return load_robot(request.param)


def random_grasps(seed: int, count: int) -> list[GraspTarget]:
    rng = np.random.default_rng(seed)
    return [
        target_at(rng.uniform(0.3, 0.7), rng.uniform(-0.3, 0.3), rng.uniform(0.012, 0.25), rng.uniform(-math.pi, math.pi))
        for _ in range(count)
    ]


def test_random_grasps_are_straight_within_the_scaled_limits_and_collision_free(robot) -> None:
    from rtgrasp_robot.planning.cartesian import path_deviation
    from rtgrasp_robot.planning.collision import CollisionChecker

    settings = PickSettings(speed_scale=0.5)
    scaled = robot.limits.scaled(settings.speed_scale)
    audit = CollisionChecker(robot, ENVELOPE.table, table_margin_m=0.0)
    for target in random_grasps(7, 20):
        plan = plan_pick(robot, target, HOME_Q_RAD, HOME_Q_RAD, ENVELOPE, settings)
        previous = HOME_Q_RAD
        for trajectory in plan.trajectories:
            np.testing.assert_array_equal(trajectory.start_rad, previous)  # exactly the current state
            check_limits(trajectory, scaled, previous, start_tolerance_rad=0.0)
            assert not trajectory.dq_rad_s[-1].any() and not trajectory.ddq_rad_s2[-1].any()  # ends at rest
            audit.check_trajectory(trajectory, period_s=0.001)  # every 1 kHz sample
            previous = trajectory.goal_rad
        assert set(plan.paths) == {"pregrasp->grasp", "grasp->lift"}
        for name, path in plan.paths.items():
            trajectory = next(t for t in plan.trajectories if t.name == name)
            position_m, rotation_rad, _ = path_deviation(robot, trajectory, path, period_s=0.001)
            assert position_m < 0.005 and rotation_rad < math.radians(1.0)
            start, goal = robot.fk(trajectory.start_rad), robot.fk(trajectory.goal_rad)
            np.testing.assert_allclose(goal[:2, 3], start[:2, 3], atol=2e-4)  # vertical
        assert [r.ok for r in plan.reports] == [True] * 4


def test_a_grasp_below_the_table_is_refused_naming_the_pair_and_the_time(robot) -> None:
    from rtgrasp_robot.errors import CollisionError

    with pytest.raises(CollisionError) as info:
        plan_pick(robot, target_at(0.5, 0.0, -0.02, 0.3), HOME_Q_RAD, HOME_Q_RAD, ENVELOPE, PickSettings())
    err = info.value
    assert err.trajectory == "pregrasp->grasp"
    assert err.first.endswith("finger") and err.second == "table"
    assert err.time_s > 0


@pytest.mark.parametrize("yaw", [math.pi, -math.pi, math.pi - 1e-9, -math.pi + 1e-9])
def test_a_yaw_at_plus_or_minus_pi_plans_the_same_grasp(robot, yaw: float) -> None:
    plan = plan_pick(robot, target_at(0.5, 0.1, 0.05, yaw), HOME_Q_RAD, HOME_Q_RAD, ENVELOPE, PickSettings())
    reference = plan_pick(robot, target_at(0.5, 0.1, 0.05, math.pi), HOME_Q_RAD, HOME_Q_RAD, ENVELOPE, PickSettings())
    np.testing.assert_allclose(robot.fk(plan.waypoints_q_rad["grasp"]), robot.fk(reference.waypoints_q_rad["grasp"]), atol=1e-3)
    np.testing.assert_allclose(plan.waypoints_q_rad["grasp"], reference.waypoints_q_rad["grasp"], atol=1e-3)


def test_joint_7_is_kept_away_from_its_limits_through_the_symmetric_yaw(robot) -> None:
    from rtgrasp_robot.planning.pick import WRIST_MARGIN_RAD

    low, high = robot.limits.q_min_rad[6], robot.limits.q_max_rad[6]
    rng = np.random.default_rng(11)
    for _ in range(12):
        yaw = rng.uniform(-math.pi, math.pi)
        plan = plan_pick(robot, target_at(0.5, rng.uniform(-0.2, 0.2), 0.05, yaw), HOME_Q_RAD, HOME_Q_RAD, ENVELOPE, PickSettings())
        for name in ("pregrasp", "grasp", "lift"):
            q7 = plan.waypoints_q_rad[name][6]
            assert low + WRIST_MARGIN_RAD - 0.05 < q7 < high - WRIST_MARGIN_RAD + 0.05, (yaw, name, q7)
        q7s = [plan.waypoints_q_rad[k][6] for k in ("pregrasp", "grasp", "lift")]
        assert max(q7s) - min(q7s) < 0.3  # no wrist flip
