"""The hand-eye solvers: conventions of every OpenCV method, residuals, outliers, bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rtgrasp_robot.calibration.poses import rotation_about
from rtgrasp_robot.calibration.solve import HAND_EYE_METHODS, MIN_SAMPLES, REFINED, ROBOT_WORLD_METHODS, solve_hand_eye
from rtgrasp_robot.errors import DegeneratePoseSetError, TooFewSamplesError
from rtgrasp_robot.geometry.transforms import make_transform, rotation_angle_rad
from tests.calibration.conftest import synthetic_samples


def errors(T, truth_T) -> tuple[float, float]:
    return float(np.linalg.norm(T[:3, 3] - truth_T[:3, 3]) * 1000), math.degrees(rotation_angle_rad(T[:3, :3], truth_T[:3, :3]))


def test_every_method_recovers_an_exact_eye_to_hand_chain(robot, pose_set, handeye, truth) -> None:
    samples = synthetic_samples(
        robot, pose_set, handeye.board, truth.intrinsics.matrix, base_T_camera=truth.base_T_camera, tcp_T_board=handeye.tcp_T_mounted()
    )
    result = solve_hand_eye(samples, handeye.board, truth.intrinsics.matrix, np.zeros(5))
    methods = {c.method for c in result.candidates}
    assert methods == set(HAND_EYE_METHODS) | set(ROBOT_WORLD_METHODS) | {REFINED}, result.failed
    for c in result.candidates:
        t_mm, r_deg = errors(c.result_T, truth.base_T_camera)
        assert t_mm < 0.5 and r_deg < 0.05, c.method
        assert errors(c.other_T, handeye.tcp_T_mounted())[0] < 0.5, c.method
    assert result.best.reprojection_rms_px < 0.01 and not result.rejected


def test_every_method_recovers_an_exact_eye_in_hand_chain(robot, pose_set, handeye, truth) -> None:
    # a camera on the flange looking at a board that stays still: reuse the pose set's arm poses
    tcp_T_camera = make_transform(rotation_about([0, 0, 1], 0.3) @ rotation_about([1, 0, 0], 0.2), [0.05, -0.03, -0.06])
    base_T_board = pose_set[0].base_T_tcp @ tcp_T_camera @ make_transform(np.eye(3), [-0.1, -0.07, 0.5])
    samples = synthetic_samples(
        robot,
        pose_set,
        handeye.board,
        truth.intrinsics.matrix,
        base_T_camera=None,
        tcp_T_board=None,
        mount="eye-in-hand",
        base_T_board=base_T_board,
        tcp_T_camera=tcp_T_camera,
    )
    result = solve_hand_eye(samples, handeye.board, truth.intrinsics.matrix, np.zeros(5), mount="eye-in-hand")
    assert len(result.candidates) == 8, result.failed
    for c in result.candidates:
        assert errors(c.result_T, tcp_T_camera)[0] < 0.5 and errors(c.result_T, tcp_T_camera)[1] < 0.05, c.method
        assert errors(c.other_T, base_T_board)[0] < 0.5, c.method


def test_one_corrupted_sample_is_rejected_with_its_reason(robot, pose_set, handeye, truth) -> None:
    samples = synthetic_samples(
        robot,
        pose_set,
        handeye.board,
        truth.intrinsics.matrix,
        base_T_camera=truth.base_T_camera,
        tcp_T_board=handeye.tcp_T_mounted(),
        corner_noise_px=0.3,
        pose_noise_mm=0.3,
    )
    bad = samples[7]
    moved = bad.base_T_tcp @ make_transform(rotation_about([1, 1, 0], math.radians(3.0)), [0.02, -0.01, 0.0])
    samples[7] = dataclasses.replace(bad, base_T_tcp=moved)
    result = solve_hand_eye(samples, handeye.board, truth.intrinsics.matrix, np.zeros(5))
    assert [i for i, _ in result.rejected] == [7], [r for _, r in result.rejected[1:]]
    assert "disagree with the other samples" in result.rejected[0][1] and "mm" in result.rejected[0][1]
    t_mm, r_deg = errors(result.best.result_T, truth.base_T_camera)
    assert t_mm < 2.0 and r_deg < 0.2
    kept = solve_hand_eye(samples, handeye.board, truth.intrinsics.matrix, np.zeros(5), reject_outliers=False)
    assert errors(kept.best.result_T, truth.base_T_camera)[0] > t_mm, "without rejection the corrupted sample pulls the result off"


def test_a_large_residual_warns_loudly(robot, pose_set, handeye, truth) -> None:
    samples = synthetic_samples(
        robot,
        pose_set,
        handeye.board,
        truth.intrinsics.matrix,
        base_T_camera=truth.base_T_camera,
        tcp_T_board=handeye.tcp_T_mounted(),
        pose_noise_mm=12.0,
    )
    result = solve_hand_eye(samples, handeye.board, truth.intrinsics.matrix, np.zeros(5), reject_outliers=False)
    assert result.warnings and "above 5 mm" in result.warnings[0] and "do not trust it" in result.warnings[0]


def test_too_few_samples_say_what_to_do(robot, pose_set, handeye, truth) -> None:
    samples = synthetic_samples(
        robot,
        pose_set[: MIN_SAMPLES - 2],
        handeye.board,
        truth.intrinsics.matrix,
        base_T_camera=truth.base_T_camera,
        tcp_T_board=handeye.tcp_T_mounted(),
    )
    with pytest.raises(TooFewSamplesError, match="collect more") as info:
        solve_hand_eye(samples, handeye.board, truth.intrinsics.matrix, np.zeros(5))
    assert info.value.usable == MIN_SAMPLES - 2 and info.value.needed == MIN_SAMPLES


def test_poor_detections_are_rejected_before_solving(robot, pose_set, handeye, truth) -> None:
    samples = synthetic_samples(
        robot, pose_set, handeye.board, truth.intrinsics.matrix, base_T_camera=truth.base_T_camera, tcp_T_board=handeye.tcp_T_mounted()
    )
    samples[3] = dataclasses.replace(samples[3], reprojection_px=4.2)
    samples[5] = dataclasses.replace(samples[5], ids=samples[5].ids[:4], corners_px=samples[5].corners_px[:4])
    result = solve_hand_eye(samples, handeye.board, truth.intrinsics.matrix, np.zeros(5))
    reasons = dict(result.rejected)
    assert "PnP reprojection 4.20 px" in reasons[3] and "only 4 board corners" in reasons[5]
    assert 3 not in result.used and 5 not in result.used


def test_a_degenerate_pose_set_is_refused(robot, handeye, truth, workcell) -> None:
    from rtgrasp_robot.calibration.poses import CalibrationPose
    from rtgrasp_robot.planning.ik import solve_ik

    home = np.array(workcell.robot.home_q_rad)
    start = robot.fk(home)
    poses = []
    for k in range(15):  # the board turned only about the approach axis
        target = start @ make_transform(rotation_about([0, 0, 1], math.radians(-40 + 6 * k)), [0.0, 0.0, 0.0])
        poses.append(CalibrationPose(target, solve_ik(robot, target, home).q_rad, np.eye(4)))
    tcp_T_board = make_transform(np.eye(3), [-handeye.board.width_m / 2, -handeye.board.height_m / 2, 0.05])
    base_T_camera = start @ make_transform(rotation_about([1, 0, 0], math.pi), [0.0, 0.0, -0.6])
    samples = synthetic_samples(robot, poses, handeye.board, truth.intrinsics.matrix, base_T_camera=base_T_camera, tcp_T_board=tcp_T_board)
    with pytest.raises(DegeneratePoseSetError, match="rotate about one axis"):
        solve_hand_eye(samples, handeye.board, truth.intrinsics.matrix, np.zeros(5))


def test_an_eye_in_hand_result_is_written_at_the_capture_pose(robot, pose_set, handeye, truth, workcell, tmp_path) -> None:
    from rtgrasp_robot.calibration.record import write_result
    from rtgrasp_robot.geometry.calibration_file import load_calibration

    tcp_T_camera = make_transform(rotation_about([0, 1, 0], 0.2), [0.06, 0.0, -0.05])
    base_T_board = pose_set[0].base_T_tcp @ tcp_T_camera @ make_transform(np.eye(3), [-0.1, -0.07, 0.5])
    samples = synthetic_samples(
        robot,
        pose_set,
        handeye.board,
        truth.intrinsics.matrix,
        base_T_camera=None,
        tcp_T_board=None,
        mount="eye-in-hand",
        base_T_board=base_T_board,
        tcp_T_camera=tcp_T_camera,
    )
    result = solve_hand_eye(samples, handeye.board, truth.intrinsics.matrix, np.zeros(5), mount="eye-in-hand")
    home = np.array(workcell.robot.home_q_rad)
    path = write_result(
        tmp_path / "arm.yaml",
        name="arm",
        result=result,
        board=handeye.board,
        intrinsics=truth.intrinsics,
        distortion=(0.0,) * 5,
        crop=None,
        samples_dir="arm-samples",
        date="2026-12-12T00:00:00Z",
        base_T_tcp_capture=robot.fk(home),
        capture_q_rad=home,
    )
    cal = load_calibration(path)
    np.testing.assert_allclose(cal.base_T_camera, robot.fk(home) @ tcp_T_camera, atol=1e-4)
    assert cal.hand_eye.mount == "eye-in-hand" and cal.hand_eye.tcp_T_board is None
    np.testing.assert_allclose(np.array(cal.hand_eye.tcp_T_camera), tcp_T_camera, atol=1e-4)
    assert cal.hand_eye.capture_q_rad == pytest.approx(tuple(home))
