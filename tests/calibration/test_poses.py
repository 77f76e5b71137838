"""The automatic pose set, and the refusal of pose sets that cannot determine a hand-eye transform."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtgrasp_robot.calibration.board import project_points
from rtgrasp_robot.calibration.poses import MIN_POSES, check_rotation_diversity, generate_pose_set, rotation_about
from rtgrasp_robot.errors import DegeneratePoseSetError
from rtgrasp_robot.geometry.transforms import invert, top_down_rotation


def test_the_automatic_set_is_reachable_in_view_and_varies_rotation(pose_set, robot, truth, handeye, envelope) -> None:
    assert len(pose_set) == 20
    corners = np.array([[0, 0, 0], [handeye.board.width_m, handeye.board.height_m, 0]])
    tilts = []
    for pose in pose_set:
        np.testing.assert_allclose(robot.fk(pose.q_rad), pose.base_T_tcp, atol=1e-3)
        assert all(lo <= v <= hi for v, (lo, hi) in zip(pose.base_T_tcp[:3, 3], (envelope.x_m, envelope.y_m, envelope.z_m)))
        camera_T_board = invert(truth.base_T_camera) @ pose.base_T_tcp @ handeye.tcp_T_mounted()
        uv = project_points(camera_T_board, corners, truth.intrinsics.matrix, np.zeros(5))
        assert np.all(uv > 0) and np.all(uv[:, 0] < 1280) and np.all(uv[:, 1] < 720)
        ray = camera_T_board[:3, 3] / np.linalg.norm(camera_T_board[:3, 3])
        tilts.append(math.degrees(math.acos(abs(camera_T_board[:3, 2] @ ray))))
    assert max(tilts) > 25 and np.std(tilts) > 5, "the board must be turned by different amounts"
    check_rotation_diversity([p.base_T_tcp[:3, :3] for p in pose_set])


def test_fewer_than_fifteen_poses_are_refused(robot, truth, handeye, envelope, workcell) -> None:
    with pytest.raises(ValueError, match=f"at least {MIN_POSES}"):
        generate_pose_set(
            robot, mount="eye-to-hand", count=10, fixed_T=truth.base_T_camera, mount_T=handeye.tcp_T_mounted(), board=handeye.board,
            camera_matrix=truth.intrinsics.matrix, image_size_px=(1280, 720), envelope=envelope, q_seed_rad=np.array(workcell.robot.home_q_rad),
        )


def test_rotations_about_one_axis_are_degenerate() -> None:
    yaw_only = [top_down_rotation(math.radians(a)) for a in range(0, 180, 12)]
    with pytest.raises(DegeneratePoseSetError, match="rotate about one axis") as info:
        check_rotation_diversity(yaw_only)
    assert "non-parallel axes" in str(info.value)


def test_too_little_rotation_is_degenerate() -> None:
    rng = np.random.default_rng(0)
    almost_still = [rotation_about(rng.normal(size=3), math.radians(2.0)) for _ in range(15)]
    with pytest.raises(DegeneratePoseSetError, match="differ in rotation by at most"):
        check_rotation_diversity(almost_still)
