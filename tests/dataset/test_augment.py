"""Augmentation moves rectangles exactly with the image."""

from __future__ import annotations

import math
import random

import cv2
import numpy as np

from rtgrasp_robot.dataset.augment import CROP_PX, AugmentSettings, affine, augment, transform_rects
from rtgrasp_robot.geometry.rectangles import GraspRect


def test_four_quarter_turns_return_the_original_within_half_a_pixel() -> None:
    rects = [GraspRect(200.0, 180.0, 0.4, 60.0, 20.0), GraspRect(150.0, 230.0, -1.2, 40.0, 15.0)]
    quarter = affine(math.pi / 2, 1.0, (0.0, 0.0), (CROP_PX, CROP_PX))
    current = rects
    for _ in range(4):
        current = transform_rects(current, quarter)
    for got, want in zip(current, rects):
        np.testing.assert_allclose(got.vertices(), want.vertices(), atol=0.5)


def test_random_augmentations_keep_rectangle_corners_on_the_same_content() -> None:
    rng = random.Random(3)
    image = np.zeros((480, 640, 3), np.uint8)
    rects = [GraspRect(320 + rng.uniform(-60, 60), 240 + rng.uniform(-40, 40), rng.uniform(-1.5, 1.5), 50, 20) for _ in range(4)]
    colours = [(255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 255, 0)]
    for rect, colour in zip(rects, colours):
        for vertex in rect.vertices():
            cv2.circle(image, tuple(int(round(c)) for c in vertex), 4, colour, -1)
    for _ in range(25):
        out, moved, m = augment(image, rects, rng, AugmentSettings())
        for rect in moved:
            index = int(np.argmin([np.abs(np.array(r.vertices()) @ m[:, :2].T + m[:, 2] - rect.vertices()).max() for r in rects]))
            for vertex in rect.vertices():
                u, v = int(round(vertex[0])), int(round(vertex[1]))
                assert tuple(int(c) for c in out[v, u]) == colours[index], "a corner marker moved with its rectangle"


def test_rectangles_leaving_the_crop_are_dropped() -> None:
    far = GraspRect(600.0, 50.0, 0.0, 40.0, 20.0)
    near = GraspRect(320.0, 240.0, 0.0, 40.0, 20.0)
    m = affine(0.0, 1.0, (0.0, 0.0), (640, 480))
    assert transform_rects([far, near], m) == [transform_rects([near], m)[0]]
