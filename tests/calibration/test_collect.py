"""Collecting samples through the driver: automatic motions are checked, manual mode takes a
sample per Enter, and a pose without the board is reported, not used."""

from __future__ import annotations

import numpy as np
import pytest

from rtgrasp_robot.calibration.collect import collect_automatic, collect_manual, load_samples, move_to, save_samples
from rtgrasp_robot.calibration.poses import CalibrationPose
from rtgrasp_robot.errors import ConfigError, PlanningError
from rtgrasp_robot.sim.mjcf import BoardPlacement
from rtgrasp_robot.trials.recovery import go_home
from rtgrasp_robot.workcell.build import build_workcell
from rtgrasp_robot.workcell.schema import load_workcell


@pytest.fixture(scope="module")
def cell():
    return build_workcell(load_workcell({}, "<test>"), "<test>", with_predictor=False)


def show_board(cell) -> None:
    he = cell.config.handeye
    cell.world.show_board(BoardPlacement(he.board, True, tuple(map(tuple, he.tcp_T_mounted()))), cell.robot.fk(cell.driver.q_rad))


def test_manual_mode_takes_a_sample_per_enter(cell, pose_set) -> None:
    he = cell.config.handeye
    lines: list[str] = []
    targets = iter(pose_set[:3])

    def operator(prompt: str) -> str:
        # the operator hand-guides the arm to the next pose, then presses Enter; then types done
        target = next(targets, None)
        if target is None:
            return "done"
        move_to(cell, target.q_rad, "hand-guided")
        return ""

    with cell.camera, cell.driver:
        show_board(cell)
        go_home(cell)
        samples = collect_manual(
            cell, he.board, cell.calibration.intrinsics.matrix, (0.0,) * 5, ask=operator, report=lines.append, count=10
        )
        go_home(cell)
    assert len(samples) == 3 and all(s.detection is not None for s in samples)
    np.testing.assert_allclose(samples[1].q_rad, pose_set[1].q_rad, atol=1e-9)
    assert lines[0].startswith("sample 1: 24 corners")


def test_a_pose_without_the_board_is_reported_and_kept_out(cell, pose_set, tmp_path) -> None:
    he = cell.config.handeye
    lines: list[str] = []
    with cell.camera, cell.driver:
        cell.world.show_board(None, cell.robot.fk(cell.driver.q_rad))  # the board fell off
        go_home(cell)
        samples = collect_automatic(
            cell, pose_set[:2], he.board, cell.calibration.intrinsics.matrix, (0.0,) * 5, settle_s=0.0, report=lines.append
        )
        go_home(cell)
    assert len(samples) == 2 and all(s.detection is None for s in samples)
    assert "not visible" in lines[0] and "No board markers" in lines[0]
    save_samples(tmp_path, samples, he.board, cell.calibration.intrinsics, (0.0,) * 5, "eye-to-hand")
    loaded = load_samples(tmp_path)
    assert not loaded.samples and [i for i, _ in loaded.without_board] == [0, 1]


def test_motions_are_checked_before_the_driver_moves(cell) -> None:
    with cell.camera, cell.driver:
        go_home(cell)
        before = cell.driver.q_rad
        beyond_the_workspace = np.array([0.0, 1.7, 0.0, -0.1, 0.0, 2.3, 0.8])  # TCP beyond x = 0.85 m
        with pytest.raises(PlanningError, match="leaves the workspace"):
            move_to(cell, beyond_the_workspace, "out of bounds")
        np.testing.assert_array_equal(cell.driver.q_rad, before)


def test_a_missing_samples_folder_says_what_to_do(tmp_path) -> None:
    with pytest.raises(ConfigError, match="written by 'rtgrasp-robot calibrate'"):
        load_samples(tmp_path / "nothing")


def test_unreachable_poses_are_skipped_with_the_reason(cell) -> None:
    he = cell.config.handeye
    lines: list[str] = []
    far = CalibrationPose(np.eye(4), np.array([2.8, 0.0, 0.0, -0.1, 0.0, 3.7, 0.0]), np.eye(4))
    with cell.camera, cell.driver:
        show_board(cell)
        go_home(cell)
        samples = collect_automatic(
            cell, [far], he.board, cell.calibration.intrinsics.matrix, (0.0,) * 5, settle_s=0.0, report=lines.append
        )
    assert samples == [] and "failed its checks" in lines[0]
