"""Shared pieces of the calibration tests: the arm, the sim camera's ground truth, a pose set."""

from __future__ import annotations

import numpy as np
import pytest

from rtgrasp_robot.calibration.poses import PoseSetRequest, generate_pose_set
from rtgrasp_robot.calibration.solve import Sample
from rtgrasp_robot.config.builtin import BUILTIN_CALIBRATION, builtin_file
from rtgrasp_robot.geometry.board import BoardConfig, board_pose, project_points
from rtgrasp_robot.geometry.calibration_file import load_calibration
from rtgrasp_robot.geometry.transforms import invert
from rtgrasp_robot.planning.trajectory_checks import SafetyEnvelope
from rtgrasp_robot.workcell.hand_eye import HandEyeConfig
from rtgrasp_robot.workcell.schema import load_workcell

TRUTH = builtin_file(BUILTIN_CALIBRATION)


@pytest.fixture(scope="session")
def workcell():
    return load_workcell({}, "<test>")


@pytest.fixture(scope="session")
def robot():
    from rtgrasp_robot.robot.model import load_robot

    return load_robot("panda")


@pytest.fixture(scope="session")
def envelope(workcell) -> SafetyEnvelope:
    ws = workcell.workspace
    return SafetyEnvelope(x_m=ws.x_m, y_m=ws.y_m, z_m=ws.z_m, table_z_m=workcell.table.origin_m[2], table_clearance_m=ws.table_clearance_m)


@pytest.fixture(scope="session")
def truth():
    return load_calibration(TRUTH)


@pytest.fixture(scope="session")
def handeye() -> HandEyeConfig:
    return HandEyeConfig()


@pytest.fixture(scope="session")
def pose_set(robot, envelope, truth, handeye, workcell):
    request = PoseSetRequest.for_handeye(
        handeye, truth.intrinsics, base_T_fixed=truth.base_T_camera, q_seed_rad=np.array(workcell.robot.home_q_rad), count=20
    )
    return generate_pose_set(robot, envelope, request)


def synthetic_samples(
    robot,
    poses,
    board: BoardConfig,
    camera_matrix,
    *,
    base_T_camera,
    tcp_T_board,
    mount: str = "eye-to-hand",
    base_T_board=None,
    tcp_T_camera=None,
    corner_noise_px: float = 0.0,
    pose_noise_mm: float = 0.0,
    seed: int = 0,
) -> list[Sample]:
    """Samples made by projecting the board's corners through the true chain, with optional noise:
    ``corner_noise_px`` is the standard deviation per image coordinate, ``pose_noise_mm`` the RMS
    length of a random TCP position error."""
    rng = np.random.default_rng(seed)
    corners = board.corners_board_m()
    ids = np.arange(len(corners))
    out = []
    for i, pose in enumerate(poses):
        G = robot.fk(pose.q_rad)
        if mount == "eye-to-hand":
            C = invert(base_T_camera) @ G @ tcp_T_board
        else:
            C = invert(G @ tcp_T_camera) @ base_T_board
        uv = project_points(C, corners, camera_matrix, np.zeros(5)) + rng.normal(0.0, corner_noise_px, (len(corners), 2))
        measured_C, rms = board_pose(ids, uv, board, camera_matrix, np.zeros(5))
        G_noisy = G.copy()
        G_noisy[:3, 3] += rng.normal(0.0, pose_noise_mm / 1000 / np.sqrt(3), 3)
        out.append(Sample(i, G_noisy, ids, uv, measured_C, rms))
    return out
