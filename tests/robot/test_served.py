"""The served-URDF check: the planner's model must be the arm's."""

from __future__ import annotations

import re

import pytest

from rtgrasp_robot.errors import RobotModelMismatchError
from rtgrasp_robot.robot.model import find_fr3_urdf, load_robot
from rtgrasp_robot.robot.served import check_served_urdf, served_model_error_m

pytest.importorskip("franky_sim", reason="the FR3 URDF ships with franky-sim (the sim extra)")


def test_the_fr3_urdf_agrees_with_the_fr3_model():
    import franky_sim

    robot = load_robot("fr3")
    assert check_served_urdf(robot, franky_sim.FR3_URDF) < 1e-9
    assert served_model_error_m(robot, find_fr3_urdf().read_text()) < 1e-9


def test_a_link_one_centimetre_longer_is_refused_with_the_distance():
    import franky_sim

    # joint 4 sits 0.0825 m along x of link 3; make it 0.0925 m
    longer, count = re.subn(r'(<joint name="joint4".*?<origin[^>]*xyz=")0\.0825', r"\g<1>0.0925", franky_sim.FR3_URDF, flags=re.DOTALL)
    assert count == 1
    with pytest.raises(RobotModelMismatchError, match=r"up to \d+\.\d mm"):
        check_served_urdf(load_robot("fr3"), longer)


def test_a_urdf_that_does_not_parse_is_refused():
    with pytest.raises(RobotModelMismatchError, match="does not parse"):
        check_served_urdf(load_robot("fr3"), "<robot name='x'><link name='a'/><joint")
