"""The automatic pose set, and the refusal of pose sets that cannot determine a hand-eye transform."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rtgrasp_robot.calibration.poses import MIN_POSES, PoseSetRequest, check_rotation_diversity, generate_pose_set, rotation_about
from rtgrasp_robot.errors import CalibrationError, DegeneratePoseSetError
from rtgrasp_robot.geometry.board import project_points
from rtgrasp_robot.geometry.transforms import invert, top_down_rotation
from rtgrasp_robot.workcell.hand_eye import HandEyeConfig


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


def test_fewer_than_fifteen_poses_are_refused(truth, handeye, workcell) -> None:
    with pytest.raises(ValueError, match=f"at least {MIN_POSES}"):
        PoseSetRequest.for_handeye(
            handeye, truth.intrinsics, base_T_fixed=truth.base_T_camera, q_seed_rad=np.array(workcell.robot.home_q_rad), count=10
        )


def test_an_unknown_mount_is_refused(truth, handeye, workcell) -> None:
    request = PoseSetRequest.for_handeye(
        handeye, truth.intrinsics, base_T_fixed=truth.base_T_camera, q_seed_rad=np.array(workcell.robot.home_q_rad)
    )
    with pytest.raises(ValueError, match="unknown mount 'eye-on-table'"):
        dataclasses.replace(request, mount="eye-on-table")


def test_the_request_takes_the_handeye_sections_views(truth, workcell) -> None:
    handeye = HandEyeConfig(poses=17, distance_m=(0.5, 0.6), tilt_deg=(10.0, 20.0), mount="eye-in-hand")
    request = PoseSetRequest.for_handeye(
        handeye, truth.intrinsics, base_T_fixed=handeye.base_T_board_still(), q_seed_rad=workcell.robot.home_q_rad
    )
    assert (request.count, request.distance_m, request.tilt_deg, request.mount) == (17, (0.5, 0.6), (10.0, 20.0), "eye-in-hand")
    np.testing.assert_array_equal(request.tcp_T_mounted, handeye.tcp_T_mounted())
    assert request.q_seed_rad.dtype == np.float64


def test_too_few_reachable_views_say_why(robot, envelope, truth, handeye, workcell) -> None:
    """A camera pose the arm cannot show the board to: every view is skipped, and the error counts why."""
    far = truth.base_T_camera.copy()
    far[:3, 3] += [3.0, 0.0, 0.0]
    request = PoseSetRequest.for_handeye(handeye, truth.intrinsics, base_T_fixed=far, q_seed_rad=np.array(workcell.robot.home_q_rad))
    with pytest.raises(CalibrationError, match=r"only 0 of 20 calibration poses are reachable .*outside the workspace"):
        generate_pose_set(robot, envelope, dataclasses.replace(request, max_candidates=20))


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
