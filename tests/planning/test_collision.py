"""Collision checking: table and self-collisions are found, named and timed; free motions pass."""

from __future__ import annotations

import numpy as np
import pytest

from rtgrasp_robot.errors import CollisionError
from rtgrasp_robot.geometry.transforms import make_transform, top_down_rotation
from rtgrasp_robot.planning.collision import CollisionChecker, TableBox
from rtgrasp_robot.planning.ik import IkSettings, solve_ik
from rtgrasp_robot.planning.trajectory import plan_joint_motion
from rtgrasp_robot.robot.model import load_robot
from tests.conftest import HOME_Q_RAD

TABLE = TableBox(top_z_m=0.0, center_xy_m=(0.5, 0.0), size_xy_m=(1.6, 1.6))
PAD_REACH_M = 0.0095  # the URDF's finger pads reach this far past the TCP


@pytest.fixture(scope="module", params=["panda", "fr3"])
def robot(request):
    return load_robot(request.param)


@pytest.fixture(scope="module")
def checker(robot):
    return CollisionChecker(robot, TABLE, table_margin_m=0.002)


def test_home_is_free(checker) -> None:
    assert checker.contact(HOME_Q_RAD) is None


def test_the_finger_pads_touch_the_table_below_their_reach(robot, checker) -> None:
    exact = IkSettings(position_tolerance_m=1e-6, rotation_tolerance_rad=1e-6)
    for z, touching in ((0.03, False), (PAD_REACH_M + 0.0025, False), (PAD_REACH_M + 0.001, True), (-0.02, True)):
        q = solve_ik(robot, make_transform(top_down_rotation(0.3), [0.5, 0.1, z]), HOME_Q_RAD, settings=exact).q_rad
        contact = checker.contact(q)
        assert (contact is not None) == touching, z
        if touching:
            assert contact.second == "table" and contact.first.endswith("finger")


def test_a_dive_into_the_table_is_refused_with_the_pair_and_the_first_time(robot, checker) -> None:
    below = solve_ik(robot, make_transform(top_down_rotation(0.0), [0.5, 0.0, -0.02]), HOME_Q_RAD).q_rad
    trajectory = plan_joint_motion(HOME_Q_RAD, below, robot.limits.scaled(0.5), name="dive")
    with pytest.raises(CollisionError) as info:
        checker.check_trajectory(trajectory)
    err = info.value
    assert err.second == "table" and err.first.startswith(robot.prefix)
    assert err.trajectory == "dive" and 0 < err.time_s <= trajectory.duration_s
    k = round(err.time_s / trajectory.dt_s)
    assert checker.contact(trajectory.q_rad[k]) is not None
    assert checker.contact(trajectory.q_rad[k - 10]) is None
    assert "dive" in str(err) and err.first in str(err) and "table" in str(err)


def test_self_collisions_are_found_and_named(robot) -> None:
    checker = CollisionChecker(robot)  # no table: only the robot's own bodies
    rng = np.random.default_rng(3)
    found = None
    for _ in range(3000):
        q = rng.uniform(robot.limits.q_min_rad, robot.limits.q_max_rad)
        found = checker.contact(q)
        if found is not None:
            break
    assert found is not None
    assert found.first.startswith(robot.prefix) and found.second.startswith(robot.prefix)
    adjacent = {frozenset((f"{robot.prefix}link{i}", f"{robot.prefix}link{i + 1}")) for i in range(7)}
    assert frozenset((found.first, found.second)) not in adjacent
    trajectory = plan_joint_motion(HOME_Q_RAD, q, robot.limits.scaled(1.0), name="fold")
    with pytest.raises(CollisionError) as info:
        checker.check_trajectory(trajectory)
    assert info.value.second != "table"


def test_the_base_link_is_not_checked_against_the_table_it_stands_on(robot) -> None:
    checker = CollisionChecker(robot, TableBox(top_z_m=0.01, center_xy_m=(0.0, 0.0), size_xy_m=(1.0, 1.0)))
    assert checker.contact(HOME_Q_RAD) is None


def test_a_negative_margin_is_refused(robot) -> None:
    with pytest.raises(ValueError, match="table_margin_m"):
        CollisionChecker(robot, TABLE, table_margin_m=-0.001)
