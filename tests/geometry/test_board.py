"""The ChArUco board: configuration, printable output at exact size, detection and its errors."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rtgrasp_robot.config.loader import load
from rtgrasp_robot.errors import BoardNotFoundError, ConfigError
from rtgrasp_robot.geometry.board import PRINT_PX_PER_MM, BoardConfig, board_image, detect_board, write_printable

K = np.array([[600.0, 0, 640], [0, 600.0, 360], [0, 0, 1]])


def test_board_settings_are_checked() -> None:
    with pytest.raises(ConfigError, match="marker_m"):
        load(BoardConfig, {"square_m": 0.02, "marker_m": 0.025}, "board.yaml")
    with pytest.raises(ConfigError, match="needs 112 markers; DICT_4X4_50 has 50"):
        load(BoardConfig, {"squares_x": 16, "squares_y": 14, "dictionary": "DICT_4X4_50"}, "board.yaml")
    with pytest.raises(ConfigError, match="choose one of"):
        load(BoardConfig, {"dictionary": "DICT_9X9_1"}, "board.yaml")


@pytest.mark.parametrize("suffix", [".png", ".pdf"])
def test_the_printable_board_has_its_exact_size(tmp_path: Path, suffix: str) -> None:
    board = BoardConfig(squares_x=7, squares_y=5, square_m=0.03, marker_m=0.022)
    out = write_printable(board, tmp_path / f"board{suffix}")
    if suffix == ".pdf":
        text = out.read_bytes()
        assert text.startswith(b"%PDF")
        # A4 landscape: 297 x 210 mm = 841.89 x 595.28 pt
        assert b"/MediaBox [ 0 0 841.8" in text and b" 595.2" in text
        return
    image = Image.open(out)
    dpi = image.info["dpi"][0]
    assert dpi == pytest.approx(PRINT_PX_PER_MM * 25.4, abs=0.01)
    assert image.size == (2970, 2100), "A4 landscape at 10 px/mm"
    pixels = np.asarray(image.convert("L"))
    # the board's squares measured in the printed image: detect it with a camera model of 1 px = 0.1 mm at 1 m
    K_print = np.array([[10000.0, 0, 0], [0, 10000.0, 0], [0, 0, 1]])
    found = detect_board(pixels, board, K_print, np.zeros(5))
    corners = found.corners_px[np.argsort(found.ids)]
    spacing_px = np.linalg.norm(np.diff(corners[: board.squares_x - 1], axis=0), axis=1)
    np.testing.assert_allclose(spacing_px, board.square_m * 1000 * PRINT_PX_PER_MM, atol=0.5)


def test_a_board_of_the_other_layout_is_named(tmp_path: Path) -> None:
    printed = BoardConfig(squares_x=6, squares_y=4, square_m=0.04, marker_m=0.03, legacy_pattern=True)
    image = np.full((800, 1000), 255, np.uint8)
    image[160:640, 140:860] = board_image(printed, 120)
    configured = dataclasses.replace(printed, legacy_pattern=False)
    with pytest.raises(BoardNotFoundError, match="legacy_pattern: true"):
        detect_board(image, configured, K, np.zeros(5))
    assert len(detect_board(image, printed, K, np.zeros(5)).ids) == printed.corner_count


def test_no_board_in_view_says_what_to_do() -> None:
    with pytest.raises(BoardNotFoundError, match="No board markers are visible") as info:
        detect_board(np.full((720, 1280, 3), 128, np.uint8), BoardConfig(), K, np.zeros(5))
    assert info.value.markers_found == 0 and info.value.corners_needed >= 4


def test_projection_with_distortion_matches_opencv() -> None:
    import cv2

    from rtgrasp_robot.geometry.board import project_points
    from rtgrasp_robot.geometry.transforms import make_transform

    rng = np.random.default_rng(3)
    points = rng.uniform([-0.2, -0.15, 0.0], [0.2, 0.15, 0.05], (50, 3))
    rvec = np.array([0.3, -0.2, 0.1])
    T = make_transform(cv2.Rodrigues(rvec)[0], [0.02, -0.03, 0.7])
    dist = np.array([0.09, -0.2, 0.001, -0.0015, 0.05])
    expected, _ = cv2.projectPoints(points, rvec, T[:3, 3], K, dist)
    np.testing.assert_allclose(project_points(T, points, K, dist), expected.reshape(-1, 2), atol=1e-6)
