"""The Cornell loader returns exactly what the synthetic generator wrote; the vertex mapping is exact."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rtgrasp_robot.dataset.cornell import BOX_SUFFIX, load_cornell, read_depth, read_object_box, read_rectangles, write_object_box
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.geometry.rectangles import GraspRect


def test_the_loader_returns_the_generated_rectangles_and_counts_nan(tmp_path: Path) -> None:
    truth = write_synthetic_cornell(tmp_path, objects=4, images_per_object=3, seed=2)
    images, report = load_cornell(tmp_path)
    assert [i.image_id for i in images] == [t.image_id for t in truth]
    for image, expected in zip(images, truth):
        assert len(image.positives) == len(expected.positives)
        for got, want in zip(image.positives, expected.positives):
            np.testing.assert_allclose(got.as_list(), want.as_list(), atol=1e-5)
        np.testing.assert_allclose(image.negatives[0].as_list(), expected.negatives[0].as_list(), atol=1e-5)
    assert report.skipped_nan == sum(t.nan_rectangles for t in truth) > 0
    assert report.positives == sum(len(t.positives) for t in truth)
    assert "skipped" in report.summary(4) and "4 objects" in report.summary(4)


def test_the_first_edge_is_the_closing_axis_and_sets_theta(tmp_path: Path) -> None:
    # A rectangle whose first edge goes from (100, 100) to (130, 70): up and to the right on
    # screen, i.e. +45 degrees counter-clockwise; 42.4 px long (the opening); 20 px jaws.
    path = tmp_path / "r.txt"
    a = np.array([100.0, 100.0])
    along = np.array([30.0, -30.0])
    across = np.array([1.0, 1.0]) / math.sqrt(2) * 20
    path.write_text("\n".join(f"{x} {y}" for x, y in [a, a + along, a + along + across, a + across]))
    (rect,), nan = read_rectangles(path)
    assert nan == 0
    assert rect.theta_rad == pytest.approx(math.pi / 4)
    assert rect.w == pytest.approx(math.hypot(30, 30)) and rect.h == pytest.approx(20)
    np.testing.assert_allclose([rect.x, rect.y], a + along / 2 + across / 2)


@given(st.floats(10, 600), st.floats(10, 400), st.floats(-math.pi / 2, math.pi / 2, exclude_max=True), st.floats(5, 150), st.floats(5, 60))
def test_vertices_round_trip(x, y, theta, w, h) -> None:
    rect = GraspRect(x, y, theta, w, h)
    back = GraspRect.from_vertices(rect.vertices())
    np.testing.assert_allclose([back.x, back.y, back.w, back.h], [rect.x, rect.y, rect.w, rect.h], atol=1e-6)
    # a closing axis at theta and at theta - pi is the same rectangle: just below +pi/2 may read back as -pi/2
    assert abs(math.sin(back.theta_rad - rect.theta_rad)) < 1e-6
    assert -math.pi / 2 <= back.theta_rad < math.pi / 2


def test_depth_comes_from_the_point_cloud(tmp_path: Path) -> None:
    write_synthetic_cornell(tmp_path, objects=1, images_per_object=1)
    images, _ = load_cornell(tmp_path)
    depth = read_depth(images[0].pcd_path)
    assert depth.shape == (480, 640) and np.nanmin(depth) == pytest.approx(1160.0) and np.isfinite(depth).sum() > 50


def test_bad_trees_are_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="does not exist"):
        load_cornell(tmp_path / "none")
    (tmp_path / "01").mkdir()
    with pytest.raises(ConfigError, match="no Cornell image"):
        load_cornell(tmp_path)
    (tmp_path / "bad.txt").write_text("1 2\n3 4\n5 6\n")
    with pytest.raises(ConfigError, match="multiple of 4"):
        read_rectangles(tmp_path / "bad.txt")


def test_an_object_box_reads_back_and_a_bad_one_is_named(tmp_path: Path) -> None:
    write_synthetic_cornell(tmp_path, objects=1, images_per_object=2, seed=2)
    first = min((tmp_path / "01").glob("pcd*r.png"))
    box_path = first.with_name(first.name.replace("r.png", BOX_SUFFIX))
    write_object_box(box_path, (10.0, 20.0, 110.0, 90.5))
    images = load_cornell(tmp_path)[0]
    assert images[0].object_box_px == (10.0, 20.0, 110.0, 90.5) and images[1].object_box_px is None
    assert read_object_box(tmp_path / "absent.txt") is None
    for text in ("1 2 3\n", "1 2 x 4\n", "50 0 10 10\n", "nan 0 1 1\n"):
        box_path.write_text(text)
        with pytest.raises(ConfigError, match="u_min v_min u_max v_max"):
            load_cornell(tmp_path)
