"""Ruckig's inputs, built once for the application's motions and every brake."""

from __future__ import annotations

import numpy as np
from franka_bridge.facts import FR3_LIMITS
from franka_bridge.profiles import rest_to_rest, to_rest

from tests.conftest import HOME_Q_RAD

DT_S = 0.001


def test_rest_to_rest_ends_on_the_control_grid_at_the_goal():
    goal = HOME_Q_RAD + 0.3
    profile = rest_to_rest(HOME_Q_RAD, goal, FR3_LIMITS.dq_max_rad_s, FR3_LIMITS.ddq_max_rad_s2, FR3_LIMITS.dddq_max_rad_s3, DT_S)
    cycles = profile.duration / DT_S
    assert abs(cycles - round(cycles)) < 1e-6
    q, dq, _ = profile.at_time(profile.duration)
    np.testing.assert_allclose(q, goal, atol=1e-9)
    np.testing.assert_allclose(dq, 0.0, atol=1e-9)


def test_to_rest_brakes_a_state_a_hair_beyond_the_velocity_bound():
    limits = FR3_LIMITS.scaled(0.5)
    moving = limits.dq_max_rad_s * (1 + 1e-6)
    profile = to_rest(HOME_Q_RAD, moving, np.zeros(7), limits.dq_max_rad_s, limits.ddq_max_rad_s2, limits.dddq_max_rad_s3, DT_S)
    _, dq, _ = profile.at_time(profile.duration)
    np.testing.assert_allclose(dq, 0.0, atol=1e-9)
    assert profile.duration > 0.0
