"""Inverse kinematics: FK(IK(T)) == T, and typed failures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtgrasp_robot.errors import UnreachableError
from rtgrasp_robot.geometry.transforms import make_transform, rotation_angle_rad, top_down_rotation
from rtgrasp_robot.planning.ik import solve_ik
from rtgrasp_robot.robot import PANDA_LIMITS
from rtgrasp_robot.robot.model import load_robot
from tests.conftest import HOME_Q_RAD

POSITION_ATOL_M = 2e-4
ROTATION_ATOL_RAD = 2e-3


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def test_fk_of_random_configurations_round_trips(panda, rng) -> None:
    for _ in range(15):
        q_true = rng.uniform(PANDA_LIMITS.q_min_rad + 0.3, PANDA_LIMITS.q_max_rad - 0.3)
        target = panda.fk(q_true)
        solution = solve_ik(panda, target, HOME_Q_RAD)
        reached = panda.fk(solution.q_rad)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < POSITION_ATOL_M
        assert rotation_angle_rad(reached[:3, :3], target[:3, :3]) < ROTATION_ATOL_RAD
        assert np.all(solution.q_rad >= PANDA_LIMITS.q_min_rad) and np.all(solution.q_rad <= PANDA_LIMITS.q_max_rad)


def test_top_down_grasps_over_the_table_round_trip(panda, rng) -> None:
    for _ in range(20):
        x, y, z = rng.uniform(0.35, 0.65), rng.uniform(-0.2, 0.2), rng.uniform(0.02, 0.3)
        target = make_transform(top_down_rotation(rng.uniform(-math.pi, math.pi)), [x, y, z])
        solution = solve_ik(panda, target, HOME_Q_RAD)
        reached = panda.fk(solution.q_rad)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < POSITION_ATOL_M
        assert rotation_angle_rad(reached[:3, :3], target[:3, :3]) < ROTATION_ATOL_RAD


def test_the_solution_closest_to_the_seed_wins(panda) -> None:
    target = panda.fk(HOME_Q_RAD)
    solution = solve_ik(panda, target, HOME_Q_RAD)
    np.testing.assert_allclose(solution.q_rad, HOME_Q_RAD, atol=1e-6)


def test_a_nearer_branch_wins_over_the_one_the_descent_from_the_seed_reaches(panda) -> None:
    from rtgrasp_robot.planning import ik

    target = panda.fk(np.array([-2.6275, 0.6883, -0.7036, -2.7172, 0.8979, 3.4078, -1.6381]))
    descent = solve_ik(panda, target, HOME_Q_RAD, settings=ik.IkSettings(joint7_samples=0))
    assert descent.seed_index == 0, "the descent from the seed converges, to a far solution"
    solution = solve_ik(panda, target, HOME_Q_RAD)
    assert solution.seed_index == ik.CLOSED_FORM
    assert np.linalg.norm(solution.q_rad - HOME_Q_RAD) < np.linalg.norm(descent.q_rad - HOME_Q_RAD) - 1.0
    assert_reaches(panda, solution.q_rad, target)


@pytest.mark.parametrize("closed_form", ["numpy", "frankik"])
def test_the_closed_form_choice_is_near_the_closest_solution_there_is(panda, rng, closed_form: str) -> None:
    if closed_form == "frankik":
        pytest.importorskip("frankik")
    from rtgrasp_robot.planning import ik
    from rtgrasp_robot.planning.analytic_ik import franka_ik, within_limits

    low, high = panda.limits.q_min_rad + 0.02, panda.limits.q_max_rad - 0.02
    grid = np.linspace(low[6], high[6], 720)
    excess = []
    for _ in range(40):
        target = panda.fk(rng.uniform(low, high))
        every = within_limits(franka_ik(target @ panda.tcp_T_flange, grid), low, high)
        closest = np.linalg.norm(every - HOME_Q_RAD, axis=1).min()
        solution = solve_ik(panda, target, HOME_Q_RAD, settings=ik.IkSettings(closed_form=closed_form))
        assert_reaches(panda, solution.q_rad, target)
        excess.append(np.linalg.norm(solution.q_rad - HOME_Q_RAD) - closest)
    excess = np.array(excess)
    assert np.all(excess > -0.01), "nothing beats a 720-angle search by more than its step"
    assert np.mean(excess < 0.05) >= 0.9 and np.median(excess) < 0.02, np.round(np.sort(excess), 3)


def test_when_the_current_seed_fails_the_closest_of_the_valid_solutions_wins(panda, monkeypatch) -> None:
    from rtgrasp_robot.planning import ik

    far, near, middle = HOME_Q_RAD + 1.0, HOME_Q_RAD + 0.1, HOME_Q_RAD + 0.5
    outcomes = iter([None, far, near, middle, HOME_Q_RAD])  # the caller's seed fails, then three converge

    def descend(robot, target, seed, low, high, cfg):
        q = next(outcomes)
        return (None if q is None else (q, 5)), 0.0, 0.0

    monkeypatch.setattr(ik, "_descend", descend)
    solution = solve_ik(panda, panda.fk(HOME_Q_RAD), HOME_Q_RAD, settings=ik.IkSettings(max_solutions=3, joint7_samples=0))
    np.testing.assert_array_equal(solution.q_rad, near)
    assert solution.seed_index == 2  # and it stopped at three: the fourth (HOME_Q_RAD itself) was never tried


def test_a_target_out_of_reach_is_a_typed_error(panda) -> None:
    with pytest.raises(UnreachableError) as info:
        solve_ik(panda, make_transform(np.eye(3), [1.5, 0.0, 0.3]), HOME_Q_RAD, target_name="pregrasp")
    assert info.value.why == "out_of_reach"
    assert info.value.target == "pregrasp"
    assert info.value.position_error_m > 0.3


# ---------------------------------------------------------------- both robots, properties, typed errors

from hypothesis import given, settings  # noqa: E402 - this part of the file (both robots, properties) keeps its imports
from hypothesis import strategies as st  # noqa: E402 - this part of the file (both robots, properties) keeps its imports

from rtgrasp_robot.planning.collision import CollisionChecker, TableBox  # noqa: E402 - this part of the file (both robots, properties) keeps its imports
from rtgrasp_robot.robot.model import RobotModel  # noqa: E402 - this part of the file (both robots, properties) keeps its imports

unit7 = st.lists(st.floats(0.0, 1.0), min_size=7, max_size=7)


def assert_reaches(robot, q: np.ndarray, target: np.ndarray) -> None:
    reached = robot.fk(q)
    assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-4
    assert rotation_angle_rad(reached[:3, :3], target[:3, :3]) < 1e-3
    assert np.all(q >= robot.limits.q_min_rad + 0.02 - 1e-12) and np.all(q <= robot.limits.q_max_rad - 0.02 + 1e-12)


@pytest.mark.parametrize("name", ["panda", "fr3"])
def test_fk_ik_round_trip_property(name: str) -> None:
    robot = load_robot(name)
    # Configurations 0.05 rad inside the limits: the solver keeps a 0.02 rad margin, and a
    # target whose only solutions lie on that margin's boundary needs no more than it.
    low, high = robot.limits.q_min_rad + 0.05, robot.limits.q_max_rad - 0.05

    @settings(max_examples=60, deadline=None, derandomize=True, database=None)
    @given(unit7)
    def round_trip(fractions) -> None:
        target = robot.fk(low + np.array(fractions) * (high - low))
        assert_reaches(robot, solve_ik(robot, target, HOME_Q_RAD).q_rad, target)

    round_trip()


@pytest.mark.parametrize("name", ["panda", "fr3"])
def test_top_down_round_trip_property(name: str) -> None:
    robot = load_robot(name)

    @settings(max_examples=60, deadline=None, derandomize=True, database=None)
    @given(st.floats(0.3, 0.7), st.floats(-0.3, 0.3), st.floats(0.02, 0.3), st.floats(-math.pi, math.pi))
    def round_trip(x, y, z, yaw) -> None:
        target = make_transform(top_down_rotation(yaw), [x, y, z])
        assert_reaches(robot, solve_ik(robot, target, HOME_Q_RAD).q_rad, target)

    round_trip()


@pytest.mark.parametrize("name", ["panda", "fr3"])
@pytest.mark.parametrize("side", [-1, 1])
def test_a_joint_7_target_near_its_limit_is_solved_inside_the_margin(name: str, side: int) -> None:
    robot = load_robot(name)
    q = HOME_Q_RAD.copy()
    q[6] = (robot.limits.q_max_rad[6] if side > 0 else robot.limits.q_min_rad[6]) - side * 0.03
    target = robot.fk(q)
    solution = solve_ik(robot, target, HOME_Q_RAD)
    assert_reaches(robot, solution.q_rad, target)


@pytest.mark.parametrize("yaw", [math.pi, -math.pi])
def test_a_yaw_of_plus_or_minus_pi_is_the_same_pose(panda, yaw: float) -> None:
    target = make_transform(top_down_rotation(yaw), [0.5, -0.1, 0.1])
    q = solve_ik(panda, target, HOME_Q_RAD).q_rad
    assert_reaches(panda, q, make_transform(top_down_rotation(-yaw), [0.5, -0.1, 0.1]))


def test_a_target_near_the_seed_is_solved_near_it(panda) -> None:
    near = HOME_Q_RAD + 0.05
    solution = solve_ik(panda, panda.fk(near), HOME_Q_RAD)
    # seven joints for six constraints: it may slide along the null space, but stays near
    assert np.linalg.norm(solution.q_rad - HOME_Q_RAD) <= np.linalg.norm(near - HOME_Q_RAD) + 0.01


def test_a_target_blocked_by_the_joint_limits_says_so() -> None:
    limits = load_robot("panda").limits
    from dataclasses import replace

    narrow = replace(limits, q_min_rad=np.r_[-0.1, limits.q_min_rad[1:]], q_max_rad=np.r_[0.1, limits.q_max_rad[1:]])
    robot = RobotModel("panda", limits=narrow)
    with pytest.raises(UnreachableError) as info:
        solve_ik(robot, make_transform(top_down_rotation(0.0), [0.0, 0.5, 0.2]), HOME_Q_RAD, target_name="grasp")
    assert info.value.why == "joint_limits"


def test_a_target_whose_solutions_all_collide_says_so(panda) -> None:
    checker = CollisionChecker(panda, TableBox(top_z_m=0.0, center_xy_m=(0.5, 0.0), size_xy_m=(1.6, 1.6)))
    with pytest.raises(UnreachableError) as info:
        solve_ik(panda, make_transform(top_down_rotation(0.0), [0.5, 0.0, -0.02]), HOME_Q_RAD, collisions=checker)
    assert info.value.why == "collision"


def test_a_malformed_target_is_a_value_error(panda) -> None:
    with pytest.raises(ValueError, match="4x4"):
        solve_ik(panda, np.eye(3), HOME_Q_RAD)
    with pytest.raises(ValueError, match="finite"):
        solve_ik(panda, np.full((4, 4), np.nan), HOME_Q_RAD)
