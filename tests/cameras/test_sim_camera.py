"""The sim camera's realism, as a function a dataset applies per frame, and its crop rendered alone."""

from __future__ import annotations

import numpy as np
import pytest

from rtgrasp_robot.cameras.sim.config_sim import SimCameraConfig
from rtgrasp_robot.cameras.sim.sim_camera import add_realism
from rtgrasp_robot.errors import CaptureError
from rtgrasp_robot.rgbd import Frame


def step_frame() -> Frame:
    depth = np.full((40, 60), 0.9, np.float32)
    depth[10:30, 20:40] = 0.8
    return Frame(color_rgb=np.full((40, 60, 3), 120, np.uint8), depth_m=depth)


def test_without_options_the_frame_is_untouched() -> None:
    frame = step_frame()
    assert add_realism(frame, SimCameraConfig(), np.random.default_rng(0)) is frame


def test_the_noise_comes_from_the_generator_given() -> None:
    config = SimCameraConfig(depth_noise_m=0.003, edge_holes=True, light_variation=0.2, texture_variation=4.0)
    a, b, c = (add_realism(step_frame(), config, np.random.default_rng(seed)) for seed in (1, 1, 2))
    np.testing.assert_array_equal(a.color_rgb, b.color_rgb)
    np.testing.assert_array_equal(a.depth_m, b.depth_m)
    assert not np.array_equal(a.color_rgb, c.color_rgb)
    assert (a.depth_m[9:11, 20:40] == 0).all() and (a.depth_m[15:25, 25:35] > 0).all(), "holes only at the step"
    assert np.abs(a.depth_m[15:25, 25:35] - 0.8).max() <= 0.02


def test_the_crop_alone_is_the_full_frames_crop_with_and_without_realism(sim_cell) -> None:
    """Without realism the camera renders only the crop's pixels; with it, the whole frame as
    before, so a seeded camera gives the same crop either way."""
    import dataclasses

    from rtgrasp_robot.cameras.sim.sim_camera import SimCamera
    from rtgrasp_robot.objects.object_set import load_objects
    from rtgrasp_robot.rgbd import crop_frame
    from tests.conftest import HOUSEHOLD, place

    mug = next(o for o in load_objects(HOUSEHOLD).objects if o.name == "red_mug")
    place(sim_cell, mug, mug.placements[2])
    k = sim_cell.calibration.intrinsics
    for config in (
        SimCameraConfig(),
        SimCameraConfig(depth_noise_m=0.002, edge_holes=True, light_variation=0.1, texture_variation=3.0, seed=5),
    ):
        whole, alone = (SimCamera(sim_cell.world, sim_cell.calibration, config) for _ in range(2))
        with whole, alone:
            expected = crop_frame(whole.capture(), sim_cell.crop, k)
            got = alone.capture_crop(sim_cell.crop, k)
        assert (got.u0_px, got.v0_px, got.intrinsics) == (expected.u0_px, expected.v0_px, expected.intrinsics)
        assert np.mean(got.depth_m == expected.depth_m) > 0.999
        assert np.mean(np.abs(got.color_rgb.astype(int) - expected.color_rgb).max(axis=2) <= 2) > 0.999
    wrong = dataclasses.replace(k, width_px=640, height_px=480)
    with (
        SimCamera(sim_cell.world, sim_cell.calibration, SimCameraConfig()) as camera,
        pytest.raises(CaptureError, match="frame is 1280x720 but the calibration is for 640x480"),
    ):
        camera.capture_crop(sim_cell.crop, wrong)
