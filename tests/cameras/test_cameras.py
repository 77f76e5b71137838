"""The synthetic camera renders the scene where the calibration says; files replay it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.cameras.camera import crop_frame
from rtgrasp_robot.cameras.files.files_camera import FilesCamera, write_frame
from rtgrasp_robot.config.objects import load_objects
from rtgrasp_robot.errors import CaptureError
from rtgrasp_robot.geometry.deprojection import pixel_ray_camera
from rtgrasp_robot.geometry.transforms import transform_points
from rtgrasp_robot.trials.context import TrialSpec
from tests.conftest import HOUSEHOLD


@pytest.fixture(scope="module")
def soda_can():
    return next(o for o in load_objects(HOUSEHOLD).objects if o.name == "soda_can")


def test_the_empty_table_deprojects_onto_the_table_plane(mock_cell) -> None:
    mock_cell.scene.clear()
    with mock_cell.camera as camera:
        frame = camera.capture()
    assert frame.color_rgb.shape == (720, 1280, 3) and frame.depth_m.dtype == np.float32
    k = mock_cell.calibration.intrinsics
    for u, v in [(100, 100), (640, 365), (1200, 700)]:
        point = transform_points(mock_cell.calibration.base_T_camera, frame.depth_m[v, u] * pixel_ray_camera(k, u, v))
        assert point[2] == pytest.approx(0.0, abs=0.002)


def test_an_object_appears_at_its_placement_with_its_height(mock_cell, soda_can) -> None:
    trial = TrialSpec(soda_can, 1)
    mock_cell.scene.place(soda_can, trial.placement)
    with mock_cell.camera as camera:
        frame = camera.capture()
    crop = crop_frame(frame, mock_cell.config.camera.crop, mock_cell.calibration.intrinsics)
    k = crop.intrinsics
    v, u = np.nonzero(crop.depth_m > 0)
    points = np.stack([(u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, np.ones_like(u, dtype=float)], 1) * crop.depth_m[v, u][:, None]
    base = transform_points(mock_cell.calibration.base_T_camera, points)
    tall = base[base[:, 2] > 0.01]
    assert tall[:, 2].max() == pytest.approx(0.122, abs=0.003)
    expected_xy = np.array(mock_cell.config.table.origin_m[:2]) + [trial.placement.x, trial.placement.y]
    np.testing.assert_allclose(tall[tall[:, 2] > 0.11][:, :2].mean(axis=0), expected_xy, atol=0.005)
    red = crop.color_rgb[crop.color_rgb.shape[0] // 2, crop.color_rgb.shape[1] // 2]
    assert red.dtype == np.uint8


def test_files_camera_replays_what_was_written(tmp_path: Path, mock_cell, soda_can) -> None:
    mock_cell.scene.place(soda_can, soda_can.placements[0])
    with mock_cell.camera as camera:
        frame = camera.capture()
    write_frame(tmp_path / "soda_can-1", frame)
    with FilesCamera(tmp_path) as files:
        files.prepare(TrialSpec(soda_can, 1))
        replayed = files.capture()
        np.testing.assert_array_equal(replayed.color_rgb, frame.color_rgb)
        np.testing.assert_allclose(replayed.depth_m, frame.depth_m, atol=0.0006)
        files.prepare(TrialSpec(soda_can, 2))
        with pytest.raises(CaptureError, match="no recorded frame"):
            files.capture()


def test_files_camera_needs_its_folder(tmp_path: Path) -> None:
    with pytest.raises(CaptureError, match="does not exist"):
        FilesCamera(tmp_path / "missing").connect()


def test_rendering_only_the_objects_window_equals_a_full_render(mock_cell) -> None:
    camera = mock_cell.camera
    with camera:
        for obj in load_objects(HOUSEHOLD).objects[::4]:
            mock_cell.scene.place(obj, obj.placements[2])
            frame = camera.capture()
            t, rgb = mock_cell.scene.render(camera._origin_base, camera._dirs_base)
            depth, color = camera._encode(t, rgb)
            np.testing.assert_array_equal(frame.depth_m, depth.reshape(frame.depth_m.shape), err_msg=obj.name)
            np.testing.assert_array_equal(frame.color_rgb, color.reshape(frame.color_rgb.shape), err_msg=obj.name)
