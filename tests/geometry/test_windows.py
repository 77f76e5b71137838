"""The object window: where it lies in the crop, its maps, and the record a trained model keeps."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.geometry.windows import (
    WINDOW_FILE,
    WINDOW_MARGIN,
    ObjectWindow,
    box_centre_extent,
    read_window_file,
    window_around,
    write_window_file,
)

CROP = (400, 400)


def test_a_small_object_gets_the_smallest_side_centred_on_it() -> None:
    window = window_around((210.0, 190.0), 40.0, CROP, 200)
    assert (window.u0_px, window.v0_px, window.side_px) == (110.0, 90.0, 200.0)


def test_a_large_object_grows_the_window_by_the_margin_up_to_the_crop() -> None:
    assert window_around((200.0, 200.0), 240.0, CROP, 200).side_px == pytest.approx(WINDOW_MARGIN * 240)
    assert window_around((200.0, 200.0), 390.0, CROP, 200).side_px == 400.0


def test_near_an_edge_the_window_slides_inside_the_crop() -> None:
    window = window_around((20.0, 390.0), 30.0, CROP, 200)
    assert (window.u0_px, window.v0_px) == (0.0, 200.0)


def test_the_two_maps_are_inverse_and_a_point_maps_back_to_the_crop() -> None:
    window = ObjectWindow(110.0, 90.0, 200.0)
    forward = np.vstack([window.window_from_crop(400), [0, 0, 1]])
    back = np.vstack([window.crop_from_window(400), [0, 0, 1]])
    assert np.allclose(forward @ back, np.eye(3))
    assert window.to_crop(0.5, 0.5, CROP) == (0.525, 0.475)
    assert window.to_crop(0.0, 1.0, CROP) == (110 / 400, 290 / 400)


def test_the_cut_shows_the_window_enlarged() -> None:
    image = np.zeros((400, 400, 3), np.uint8)
    image[140:160, 150:170] = 255  # a 20 px square whose top-left lies 40 px right and 50 px down of the window's
    cut = ObjectWindow(110.0, 90.0, 200.0).cut(image, 400)
    rows, cols = np.nonzero(cut[..., 0] > 200)  # crop pixel u lands on (u - u0) * 2; the half-way pixels blend
    assert (cols.min(), rows.min()) == (80, 100) and (cols.max(), rows.max()) == (118, 138)


def test_the_box_of_points() -> None:
    assert box_centre_extent(np.array([[10.0, 20.0], [30.0, 80.0]])) == ((20.0, 50.0), 60.0)


def test_a_bad_side_is_refused() -> None:
    with pytest.raises(ValueError, match="positive side"):
        window_around((0.0, 0.0), 1.0, CROP, 0)


def test_the_record_reads_back_and_a_bad_one_is_named(tmp_path: Path) -> None:
    assert read_window_file(tmp_path) is None
    write_window_file(tmp_path, 200)
    assert read_window_file(tmp_path) == 200.0
    path = tmp_path / WINDOW_FILE
    for text, key in (
        ("{", ""),
        (json.dumps({"format": "x"}), "format"),
        (json.dumps({"format": "rtgrasp-object-window/1", "side_px": -3}), "side_px"),
    ):
        path.write_text(text)
        with pytest.raises(ConfigError) as err:
            read_window_file(tmp_path)
        assert err.value.key == key
