"""The robot models: each arm's own URDF, the same kinematics, SRDF-filtered collision pairs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.robot import FR3_LIMITS, PANDA_LIMITS
from rtgrasp_robot.robot.model import RobotModel, load_robot
from tests.conftest import HOME_Q_RAD

unit = st.lists(st.floats(0.0, 1.0), min_size=7, max_size=7)


def test_each_robot_loads_its_own_urdf() -> None:
    panda, fr3 = load_robot("panda"), load_robot("fr3")
    assert panda.urdf_path.name == "panda.urdf" and "example-robot-data" in str(panda.urdf_path)
    assert fr3.urdf_path.name == "fr3.urdf" and "franky_sim" in str(fr3.urdf_path)
    assert (panda.tcp_frame, fr3.tcp_frame) == ("panda_hand_tcp", "fr3_hand_tcp")
    assert panda.dof == fr3.dof == 7
    np.testing.assert_array_equal(panda.model.upperPositionLimit, PANDA_LIMITS.q_max_rad)
    np.testing.assert_array_equal(fr3.model.lowerPositionLimit, FR3_LIMITS.q_min_rad)


@settings(max_examples=50, deadline=None)
@given(unit)
def test_panda_and_fr3_share_their_kinematics(fractions) -> None:
    q = FR3_LIMITS.q_min_rad + np.array(fractions) * (FR3_LIMITS.q_max_rad - FR3_LIMITS.q_min_rad)
    np.testing.assert_allclose(load_robot("panda").fk(q), load_robot("fr3").fk(q), atol=1e-9)


def test_the_tcp_is_0_1034_m_past_the_flange_along_the_approach() -> None:
    robot = load_robot("panda")
    q = HOME_Q_RAD
    tcp = robot.fk(q)
    hand = robot.frame_positions(q)["panda_hand"]
    np.testing.assert_allclose(tcp[:3, 3] - hand, 0.1034 * tcp[:3, 2], atol=1e-9)


@pytest.mark.parametrize("name", ["panda", "fr3"])
def test_self_collision_pairs_follow_the_srdf(name: str) -> None:
    robot = load_robot(name)
    p = robot.prefix
    geometry = robot.collision_model
    pairs = {
        frozenset((robot.link_of(geometry.geometryObjects[c.first].name), robot.link_of(geometry.geometryObjects[c.second].name)))
        for c in geometry.collisionPairs
    }
    assert frozenset((f"{p}link6", f"{p}link7")) not in pairs  # adjacent
    assert frozenset((f"{p}link0", f"{p}link1")) not in pairs  # adjacent
    assert frozenset((f"{p}hand", f"{p}leftfinger")) not in pairs  # adjacent
    assert frozenset((f"{p}link1", f"{p}hand")) in pairs  # can touch: checked
    assert frozenset((f"{p}link0", f"{p}link7")) in pairs
    assert len(pairs) == 20


def test_an_unknown_robot_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="panda or fr3"):
        RobotModel("ur5")
