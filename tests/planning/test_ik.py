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

HOME = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])
POSITION_ATOL_M = 2e-4
ROTATION_ATOL_RAD = 2e-3


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def test_fk_of_random_configurations_round_trips(panda, rng) -> None:
    for _ in range(15):
        q_true = rng.uniform(PANDA_LIMITS.q_min_rad + 0.3, PANDA_LIMITS.q_max_rad - 0.3)
        target = panda.fk(q_true)
        solution = solve_ik(panda, target, HOME)
        reached = panda.fk(solution.q_rad)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < POSITION_ATOL_M
        assert rotation_angle_rad(reached[:3, :3], target[:3, :3]) < ROTATION_ATOL_RAD
        assert np.all(solution.q_rad >= PANDA_LIMITS.q_min_rad) and np.all(solution.q_rad <= PANDA_LIMITS.q_max_rad)


def test_top_down_grasps_over_the_table_round_trip(panda, rng) -> None:
    for _ in range(20):
        x, y, z = rng.uniform(0.35, 0.65), rng.uniform(-0.2, 0.2), rng.uniform(0.02, 0.3)
        target = make_transform(top_down_rotation(rng.uniform(-math.pi, math.pi)), [x, y, z])
        solution = solve_ik(panda, target, HOME)
        reached = panda.fk(solution.q_rad)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < POSITION_ATOL_M
        assert rotation_angle_rad(reached[:3, :3], target[:3, :3]) < ROTATION_ATOL_RAD


def test_the_solution_closest_to_the_seed_wins(panda) -> None:
    target = panda.fk(HOME)
    solution = solve_ik(panda, target, HOME)
    np.testing.assert_allclose(solution.q_rad, HOME, atol=1e-6)
    assert solution.seed_index == 0


def test_a_target_out_of_reach_is_a_typed_error(panda) -> None:
    with pytest.raises(UnreachableError) as info:
        solve_ik(panda, make_transform(np.eye(3), [1.5, 0.0, 0.3]), HOME, target_name="pregrasp")
    assert info.value.why == "out_of_reach"
    assert info.value.target == "pregrasp"
    assert info.value.position_error_m > 0.3
