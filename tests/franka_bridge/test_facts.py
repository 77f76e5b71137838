"""The application reads every robot fact from the bridge's one table, and the table holds together."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from franka_bridge import checks
from franka_bridge.facts import FACTS_BY_MODEL, FRANKA_HAND, LIMITS_BY_MODEL

from rtgrasp_robot.drivers.bridge.config_bridge import BridgeDriverConfig
from rtgrasp_robot.drivers.driver import Driver
from rtgrasp_robot.drivers.mock.config_mock import MockDriverConfig
from rtgrasp_robot.drivers.mock.mock_driver import MockDriver
from rtgrasp_robot.planning.pick import PickSettings
from rtgrasp_robot.predictors.geometric.config_geometric import GeometricPredictorConfig
from rtgrasp_robot.robot.limits import limits_for
from rtgrasp_robot.robot.model import FINGER_OPEN_M, load_robot
from rtgrasp_robot.sim.mjcf import FINGER_TRAVEL_M
from rtgrasp_robot.workcell.schema import GraspConfig


@pytest.mark.parametrize("model", sorted(FACTS_BY_MODEL))
def test_the_application_uses_the_bridges_limits(model):
    assert limits_for(model) is LIMITS_BY_MODEL[model] is checks.LIMITS_BY_MODEL[model]
    assert load_robot(model).limits is LIMITS_BY_MODEL[model]


def test_gripper_defaults_are_the_hands():
    opening = FRANKA_HAND.max_width_m
    assert MockDriverConfig().max_width_m == BridgeDriverConfig().max_width_m == opening
    assert GeometricPredictorConfig().gripper_opening_m == opening
    assert PickSettings().open_width_m == Driver.max_width_m == opening
    assert FINGER_OPEN_M == FINGER_TRAVEL_M == opening / 2
    grasp = inspect.signature(MockDriver.gripper_grasp).parameters
    assert grasp["speed_m_s"].default == FRANKA_HAND.max_speed_m_s
    assert grasp["epsilon_outer_m"].default == opening


def test_a_planned_grasp_asks_at_most_the_continuous_force():
    from rtgrasp_robot.config.loader import load
    from rtgrasp_robot.errors import ConfigError

    assert FRANKA_HAND.continuous_force_n < FRANKA_HAND.max_force_n
    assert load(GraspConfig, {"force_n": FRANKA_HAND.continuous_force_n}, "<test>").force_n == FRANKA_HAND.continuous_force_n
    with pytest.raises(ConfigError, match="force_n"):
        load(GraspConfig, {"force_n": FRANKA_HAND.continuous_force_n + 1.0}, "<test>")


@pytest.mark.parametrize("model", sorted(FACTS_BY_MODEL))
def test_the_urdf_tcp_is_the_hands(model):
    robot = load_robot(model)
    np.testing.assert_allclose(robot.tcp_T_flange @ FRANKA_HAND.flange_T_tcp(), np.eye(4), atol=1e-9)


def test_the_handshake_sends_only_the_limit_arrays():
    sent = LIMITS_BY_MODEL["fr3"].as_dict()
    assert sorted(sent) == sorted(["q_min_rad", "q_max_rad", "dq_max_rad_s", "ddq_max_rad_s2", "dddq_max_rad_s3"])
    assert sent["dq_max_rad_s"] == [2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26]
