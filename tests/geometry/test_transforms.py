"""Rigid-transform helpers."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from rtgrasp_robot.geometry.transforms import invert, make_transform, rot_x, rot_y, rot_z, top_down_rotation, wrap_half_pi

angles = st.floats(-math.pi, math.pi)


@given(angles, angles, angles, st.lists(st.floats(-2, 2), min_size=3, max_size=3))
def test_invert_is_the_inverse(a: float, b: float, c: float, p: list[float]) -> None:
    T = make_transform(rot_z(a) @ rot_y(b) @ rot_x(c), p)
    np.testing.assert_allclose(invert(T) @ T, np.eye(4), atol=1e-12)


@given(angles)
def test_top_down_rotation_points_down_and_closes_along_yaw(yaw: float) -> None:
    R = top_down_rotation(yaw)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == np.float64(1.0) or abs(np.linalg.det(R) - 1) < 1e-12
    np.testing.assert_allclose(R[:, 2], [0, 0, -1])
    np.testing.assert_allclose(R[:, 1], [math.cos(yaw), math.sin(yaw), 0], atol=1e-12)


@given(st.floats(-20, 20))
def test_wrap_half_pi_keeps_the_line(angle: float) -> None:
    wrapped = wrap_half_pi(angle)
    assert -math.pi / 2 <= wrapped < math.pi / 2
    assert abs(math.sin(wrapped - angle)) < 1e-9
