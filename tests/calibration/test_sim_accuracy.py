"""Accuracy in simulation: the board rendered on the hand in MuJoCo, at the automatic poses.

The camera renders with per-pixel image noise; the board is detected in the images. The
recovered ``base_T_camera`` must be within 2 mm and 0.2 degrees of the sim camera's ground truth,
and within 5 mm and 0.5 degrees after adding 1 px of corner noise (standard deviation per image
coordinate) and 1 mm of TCP position noise (RMS) to every sample.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rtgrasp_robot.calibration.collect import collect_automatic
from rtgrasp_robot.calibration.poses import PoseSetRequest, generate_pose_set, rotation_about
from rtgrasp_robot.calibration.solve import solve_hand_eye
from rtgrasp_robot.geometry.board import board_pose
from rtgrasp_robot.geometry.transforms import make_transform, rotation_angle_rad
from rtgrasp_robot.sim.mjcf import BoardPlacement
from rtgrasp_robot.trials.recovery import go_home
from rtgrasp_robot.workcell.build import build_workcell
from rtgrasp_robot.workcell.schema import load_workcell

CLEAN_MM, CLEAN_DEG = 2.0, 0.2
NOISY_MM, NOISY_DEG = 5.0, 0.5


def error(T, truth_T) -> tuple[float, float]:
    return float(np.linalg.norm(T[:3, 3] - truth_T[:3, 3]) * 1000), math.degrees(rotation_angle_rad(T[:3, :3], truth_T[:3, :3]))


@pytest.fixture(scope="module")
def collected():
    config = load_workcell({"camera": {"type": "sim", "texture_variation": 4.0, "seed": 7}}, "<test>")
    cell = build_workcell(config, "<test>", with_predictor=False)
    he = config.handeye
    truth = cell.calibration.base_T_camera
    rough = truth @ make_transform(rotation_about([1.0, 2.0, 3.0], math.radians(3.0)), [0.03, -0.02, 0.02])
    request = PoseSetRequest.for_handeye(
        he, cell.calibration.intrinsics, base_T_fixed=rough, q_seed_rad=np.array(config.robot.home_q_rad), count=20
    )
    poses = generate_pose_set(cell.robot, cell.envelope, request)
    skipped: list[str] = []
    with cell.camera, cell.driver:
        cell.world.show_board(BoardPlacement(he.board, True, tuple(map(tuple, he.tcp_T_mounted()))), cell.robot.fk(cell.driver.q_rad))
        go_home(cell)
        samples = collect_automatic(
            cell, poses, he.board, cell.calibration.intrinsics.matrix, (0.0,) * 5, settle_s=0.05, report=skipped.append
        )
    return cell, samples, skipped


def test_the_board_is_seen_at_every_pose(collected) -> None:
    _, samples, skipped = collected
    assert len(samples) >= 18, skipped
    assert all(s.detection is not None for s in samples), [s.problem for s in samples if s.detection is None]
    assert all(s.image_rgb.std() > 1.0 for s in samples), "the images carry noise"


def test_clean_samples_recover_the_ground_truth(collected) -> None:
    cell, samples, _ = collected
    he = cell.config.handeye
    result = solve_hand_eye([s.as_sample() for s in samples], he.board, cell.calibration.intrinsics.matrix, np.zeros(5))
    t_mm, r_deg = error(result.best.result_T, cell.calibration.base_T_camera)
    assert t_mm < CLEAN_MM and r_deg < CLEAN_DEG, (result.best.method, t_mm, r_deg)
    assert error(result.best.other_T, he.tcp_T_mounted())[0] < CLEAN_MM, "the board's mount is recovered too"
    assert not result.warnings and not result.rejected


def test_noisy_corners_and_poses_stay_within_bounds(collected) -> None:
    cell, samples, _ = collected
    he = cell.config.handeye
    K = cell.calibration.intrinsics.matrix
    rng = np.random.default_rng(11)
    noisy = []
    for s in (x.as_sample() for x in samples):
        corners = s.corners_px + rng.normal(0.0, 1.0, s.corners_px.shape)
        camera_T_board, rms = board_pose(s.ids, corners, he.board, K, np.zeros(5))
        base_T_tcp = s.base_T_tcp.copy()
        base_T_tcp[:3, 3] += rng.normal(0.0, 1.0e-3 / math.sqrt(3), 3)
        noisy.append(dataclasses.replace(s, base_T_tcp=base_T_tcp, corners_px=corners, camera_T_board=camera_T_board, reprojection_px=rms))
    result = solve_hand_eye(noisy, he.board, K, np.zeros(5))
    t_mm, r_deg = error(result.best.result_T, cell.calibration.base_T_camera)
    assert t_mm < NOISY_MM and r_deg < NOISY_DEG, (result.best.method, t_mm, r_deg)
