"""The sim camera's realism, as a function a dataset applies per frame."""

from __future__ import annotations

import numpy as np

from rtgrasp_robot.cameras.camera import Frame
from rtgrasp_robot.cameras.sim.config_sim import SimCameraConfig
from rtgrasp_robot.cameras.sim.sim_camera import add_realism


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
