"""The rectangle metric: hand-worked cases and exact IoU against an independent implementation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtgrasp_robot.evaluation.metric import angle_difference_rad, grasp_correct, rotated_iou
from rtgrasp_robot.geometry.rectangles import rect_polygons

GT = np.array([[200.0, 200.0, 0.3, 60.0, 20.0]])


@pytest.mark.parametrize(
    ("prediction", "correct"),
    [
        ((200, 200, 0.3), True),  # identical
        ((200 + 60 * 0.55 * math.cos(0.3), 200 - 60 * 0.55 * math.sin(0.3), 0.3), True),  # shifted along: IoU 0.29
        ((200 + 60 * 0.75 * math.cos(0.3), 200 - 60 * 0.75 * math.sin(0.3), 0.3), False),  # shifted along: IoU 0.14
        ((200, 200, 0.3 + math.radians(29)), True),
        ((200, 200, 0.3 + math.radians(31)), False),
        ((200, 200, 0.3 + math.pi), True),  # theta and theta + pi are the same grasp
        ((200, 200, 0.3 - math.pi + math.radians(10)), True),
        ((200, 230, 0.3), False),  # tiny overlap
    ],
)
def test_hand_worked_cases(prediction, correct: bool) -> None:
    assert grasp_correct(prediction, GT) is correct


def test_any_of_several_ground_truths_counts() -> None:
    many = np.vstack([GT, [[100.0, 100.0, -1.0, 50.0, 20.0]]])
    assert grasp_correct((100, 100, -1.0), many) and not grasp_correct((100, 100, 0.5), many)
    assert not grasp_correct((100, 100, 0.5), np.zeros((0, 5)))


def _clip(subject: np.ndarray, clipper: np.ndarray) -> np.ndarray:
    """Sutherland-Hodgman: the part of convex polygon ``subject`` inside convex ``clipper`` (CCW)."""
    out = list(subject)
    for i in range(len(clipper)):
        a, b = clipper[i], clipper[(i + 1) % len(clipper)]
        current, out = out, []
        for j in range(len(current)):
            p, q = current[j], current[(j + 1) % len(current)]
            if _left_of(a, b, q):
                if not _left_of(a, b, p):
                    out.append(_intersect(p, q, a, b))
                out.append(q)
            elif _left_of(a, b, p):
                out.append(_intersect(p, q, a, b))
        if not out:
            return np.zeros((0, 2))
    return np.array(out)


def _left_of(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> bool:
    """Whether ``p`` is on the left of (or on) the directed edge a -> b."""
    return bool((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0)


def _intersect(p, q, a, b):
    d1, d2 = q - p, b - a
    t = ((a[0] - p[0]) * d2[1] - (a[1] - p[1]) * d2[0]) / (d1[0] * d2[1] - d1[1] * d2[0])
    return p + t * d1


def _area(poly: np.ndarray) -> float:
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _ccw(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    signed = np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))
    return poly if signed > 0 else poly[::-1]


def test_iou_agrees_with_an_independent_polygon_clipper_on_10000_pairs() -> None:
    rng = np.random.default_rng(0)
    n = 10_000
    a = np.column_stack(
        [rng.uniform(150, 250, n), rng.uniform(150, 250, n), rng.uniform(-1.6, 1.6, n), rng.uniform(10, 90, n), rng.uniform(5, 40, n)]
    )
    b = np.column_stack(
        [rng.uniform(150, 250, n), rng.uniform(150, 250, n), rng.uniform(-1.6, 1.6, n), rng.uniform(10, 90, n), rng.uniform(5, 40, n)]
    )
    ours = rotated_iou(a, b)
    pa, pb = rect_polygons(a), rect_polygons(b)
    reference = np.empty(n)
    for i in range(n):
        sa, sb = _ccw(pa[i]), _ccw(pb[i])
        inter = _area(_clip(sa, sb))
        reference[i] = inter / (_area(sa) + _area(sb) - inter)
    np.testing.assert_allclose(ours, reference, atol=1e-9)
    assert (ours > 0).sum() > 1000, "the pairs overlap often enough to test something"


def test_angle_difference_is_taken_modulo_pi() -> None:
    assert angle_difference_rad(0.1, 0.1 + math.pi) == pytest.approx(0.0, abs=1e-12)
    assert angle_difference_rad(-1.5, 1.5) == pytest.approx(math.pi - 3.0)
