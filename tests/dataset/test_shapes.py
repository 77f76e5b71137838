"""The miniature grasping task: each category's grasps follow its rule, and Cornell reads it back."""

from __future__ import annotations

import math
import random

import cv2
import numpy as np
import pytest

from rtgrasp_robot.dataset.cornell import load_cornell
from rtgrasp_robot.dataset.cornell_objects import read_object_map
from rtgrasp_robot.dataset.shapes import (
    SHAPE_CATEGORIES,
    make_shape,
    write_shapes_cornell,
)


def inside(polygon: np.ndarray, x: float, y: float) -> bool:
    return cv2.pointPolygonTest(polygon.astype(np.float32), (float(x), float(y)), False) >= 0


@pytest.mark.parametrize("category", SHAPE_CATEGORIES)
def test_positives_grasp_the_rule_part_across_it(category: str) -> None:
    rng = random.Random(3)
    for _ in range(20):
        axis = rng.uniform(-math.pi, math.pi)
        shape = make_shape(category, 320.0, 240.0, axis, rng)
        part = shape.polygons[shape.grasp_part]
        for rect in shape.positives:
            assert inside(part, rect.x, rect.y)
            if category != "ball":
                # the closing axis is perpendicular to the grasped part's long axis
                assert abs(math.cos(rect.theta_rad - axis)) < 1e-9


def test_hammer_and_mug_grasps_lie_away_from_the_centre() -> None:
    rng = random.Random(0)
    for category, least_px in (("hammer", 30.0), ("mug", 50.0)):
        shape = make_shape(category, 320.0, 240.0, 0.3, rng)
        assert min(math.hypot(r.x - 320.0, r.y - 240.0) for r in shape.positives) > least_px
    hammer = make_shape("hammer", 320.0, 240.0, 0.0, rng)
    head_x = hammer.polygons[1][:, 0].mean()
    assert all(abs(r.x - head_x) < abs(r.x - (2 * 320.0 - head_x)) for r in hammer.positives)  # nearer the head than the far end


def test_unknown_category_is_named() -> None:
    with pytest.raises(ValueError, match="stick, ball, hammer, mug"):
        make_shape("spoon", 0.0, 0.0, 0.0, random.Random(0))


def test_tree_reads_back_with_its_object_map(tmp_path) -> None:
    written = write_shapes_cornell(tmp_path, objects_per_category=2, images_per_object=2, seed=4)
    images, _ = load_cornell(tmp_path / "cornell")
    assert [i.image_id for i in images] == [w[0] for w in written]
    by_id = {i.image_id: i for i in images}
    for image_id, shape in written:
        got = by_id[image_id].positives
        assert len(got) == len(shape.positives)
        assert all(abs(a.x - b.x) < 1e-3 and abs(a.y - b.y) < 1e-3 for a, b in zip(got, shape.positives))
    mapping = read_object_map(tmp_path / "objects.csv")
    assert {e.category for e in mapping.values()} == set(SHAPE_CATEGORIES)
    assert len({e.object_id for e in mapping.values()}) == 8


def test_jaw_size_sets_every_rectangle_of_every_category() -> None:
    for category in SHAPE_CATEGORIES:
        shape = make_shape(category, 320.0, 240.0, 0.4, random.Random(1), jaw_px=36.0)
        assert {r.h for r in (*shape.positives, *shape.negatives)} == {36.0}
