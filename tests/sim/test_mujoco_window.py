"""The MuJoCo world renders a window of its camera's image alone, with the full frame's pixels there."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rtgrasp_robot.objects.object_set import load_objects
from tests.conftest import HOUSEHOLD, place


def agreement(window, full, crop) -> tuple[float, float]:
    """The share of pixels whose depth is the same and whose colour is within 2 levels."""
    rows = slice(crop.v0_px, crop.v0_px + crop.height_px)
    cols = slice(crop.u0_px, crop.u0_px + crop.width_px)
    same_depth = float(np.mean(window.depth_m == full.depth_m[rows, cols]))
    close_colour = float(np.mean(np.abs(window.color_rgb.astype(int) - full.color_rgb[rows, cols]).max(axis=2) <= 2))
    return same_depth, close_colour


@pytest.mark.parametrize("window", [None, (0, 0, 96, 64), (1100, 600, 180, 120), (517, 203, 33, 77)])
def test_a_window_renders_the_pixels_of_the_whole_frame_there(sim_cell, window) -> None:
    banana = next(o for o in load_objects(HOUSEHOLD).objects if o.name == "banana")
    place(sim_cell, banana, banana.placements[1])
    crop = (
        sim_cell.crop
        if window is None
        else dataclasses.replace(sim_cell.crop, u0_px=window[0], v0_px=window[1], width_px=window[2], height_px=window[3])
    )
    world = sim_cell.world
    full = world.render(sim_cell.calibration)
    part = world.render_window(sim_cell.calibration, crop)
    assert part.depth_m.shape == (crop.height_px, crop.width_px) and part.color_rgb.shape == (crop.height_px, crop.width_px, 3)
    same_depth, close_colour = agreement(part, full, crop)
    assert same_depth > 0.999 and close_colour > 0.999, (same_depth, close_colour)
    if window is None:
        assert (part.depth_m > 0).all() and np.ptp(part.depth_m) > 0.02, "the crop shows the table and the banana on it"
    again = world.render(sim_cell.calibration)
    assert np.array_equal(again.depth_m, full.depth_m) and np.array_equal(again.color_rgb, full.color_rgb), "the whole frame is as before"
