"""Homogeneous transforms as 4x4 numpy arrays.

Names follow ``a_T_b``: the transform that maps coordinates in frame ``b`` to frame ``a``
(``p_a = a_T_b @ p_b``), so chains read left to right: ``base_T_grasp = base_T_camera @
camera_T_grasp``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray


def make_transform(rotation: ArrayLike, translation_m: ArrayLike) -> NDArray[np.float64]:
    """Assemble a 4x4 transform.

    Args:
        rotation: 3x3 rotation matrix.
        translation_m: Translation [m], shape (3,).

    Returns:
        The 4x4 homogeneous transform.
    """
    out = np.eye(4)
    out[:3, :3] = np.asarray(rotation, dtype=float)
    out[:3, 3] = np.asarray(translation_m, dtype=float)
    return out


def invert(a_T_b: ArrayLike) -> NDArray[np.float64]:
    """Invert a rigid transform: returns ``b_T_a``."""
    a_T_b = np.asarray(a_T_b, dtype=float)
    rotation = a_T_b[:3, :3]
    return make_transform(rotation.T, -rotation.T @ a_T_b[:3, 3])


def rot_x(angle_rad: float) -> NDArray[np.float64]:
    """Rotation about x by ``angle_rad`` [rad]."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle_rad: float) -> NDArray[np.float64]:
    """Rotation about y by ``angle_rad`` [rad]."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle_rad: float) -> NDArray[np.float64]:
    """Rotation about z by ``angle_rad`` [rad]."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def transform_points(a_T_b: ArrayLike, points_b: ArrayLike) -> NDArray[np.float64]:
    """Map points from frame b to frame a.

    Args:
        a_T_b: 4x4 transform.
        points_b: Points in frame b, shape (..., 3).

    Returns:
        The points in frame a, same shape.
    """
    a_T_b = np.asarray(a_T_b, dtype=float)
    points_b = np.asarray(points_b, dtype=float)
    return points_b @ a_T_b[:3, :3].T + a_T_b[:3, 3]


def top_down_rotation(yaw_rad: float) -> NDArray[np.float64]:
    """Orientation of a top-down parallel gripper in the base frame.

    The TCP's z axis (approach) points along the base's -z, and its y axis (the direction the
    fingers close along) is horizontal at ``yaw_rad`` from the base's x axis.

    Args:
        yaw_rad: Yaw of the closing axis about the base's z axis [rad].

    Returns:
        The 3x3 rotation ``base_R_tcp``.
    """
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    x_axis = [-s, c, 0.0]
    y_axis = [c, s, 0.0]
    z_axis = [0.0, 0.0, -1.0]
    return np.column_stack([x_axis, y_axis, z_axis])


def wrap_half_pi(angle_rad: float) -> float:
    """Wrap an axis angle into [-pi/2, pi/2): a line is the same under a half turn.

    Angles already in range are returned exactly.
    """
    if -math.pi / 2 <= angle_rad < math.pi / 2:
        return angle_rad
    return (angle_rad + math.pi / 2) % math.pi - math.pi / 2


def rotation_angle_rad(rotation_a: ArrayLike, rotation_b: ArrayLike) -> float:
    """Geodesic angle between two rotations [rad]."""
    relative = np.asarray(rotation_a, dtype=float).T @ np.asarray(rotation_b, dtype=float)
    cos_angle = (np.trace(relative) - 1.0) / 2.0
    return float(math.acos(max(-1.0, min(1.0, cos_angle))))
