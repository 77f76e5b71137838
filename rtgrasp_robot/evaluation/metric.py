"""The rectangle metric: a prediction is correct when, for any ground-truth rectangle, the IoU
exceeds 25% and the angle difference, taken modulo pi, is under 30 degrees.

RT-Grasp predicts only p = {x, y, theta}. As in the paper, it becomes a rectangle with the
ground truth's size: compared with a ground-truth rectangle (x', y', theta', w', h'), the
prediction is the rectangle (x, y, theta, w', h'), i.e. that same rectangle's opening width w'
and jaw size h'.

Width: every predictor is scored this way, GR-ConvNet too, so all are compared on centre and
angle alike. GR-ConvNet's own predicted opening width is reported (``width_px`` in the
predictions file, and in its prediction text) but not scored; Kumra et al. scored it with its
predicted width, so its figures here are not theirs.

IoU is exact: rotated rectangles are intersected as polygons with shapely 2, vectorised over
all pairs at once.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rtgrasp_robot.geometry.rectangles import rect_polygons

IOU_THRESHOLD = 0.25
ANGLE_THRESHOLD_RAD = math.radians(30.0)


def angle_difference_rad(a: NDArray, b: NDArray) -> NDArray[np.float64]:
    """Difference of axis angles modulo pi, in [0, pi/2] [rad]."""
    d = np.abs((np.asarray(a, dtype=float) - np.asarray(b, dtype=float)) % math.pi)
    return np.minimum(d, math.pi - d)


def rotated_iou(rects_a: NDArray, rects_b: NDArray) -> NDArray[np.float64]:
    """IoU of rectangle pairs, rows ``[x, y, theta, w, h]``, (N, 5) each, exactly."""
    import shapely

    a = shapely.polygons(rect_polygons(rects_a))
    b = shapely.polygons(rect_polygons(rects_b))
    inter = shapely.area(shapely.intersection(a, b))
    union = shapely.area(a) + shapely.area(b) - inter
    return np.where(union > 0, inter / np.maximum(union, 1e-12), 0.0)


def prediction_rects(prediction_xyt: ArrayLike, ground_truth: ArrayLike) -> NDArray[np.float64]:
    """The prediction as rectangles sized like each ground truth: (N, 5) from (3,) and (N, 5)."""
    gt = np.asarray(ground_truth, dtype=float).reshape(-1, 5)
    x, y, theta = np.asarray(prediction_xyt, dtype=float)
    return np.column_stack([np.full(len(gt), x), np.full(len(gt), y), np.full(len(gt), theta), gt[:, 3], gt[:, 4]])


def grasp_correct(prediction_xyt: ArrayLike, ground_truth: ArrayLike) -> bool:
    """Whether a predicted (x [px], y [px], theta [rad]) matches any ground-truth rectangle."""
    gt = np.asarray(ground_truth, dtype=float).reshape(-1, 5)
    if not len(gt):
        return False
    predicted = prediction_rects(prediction_xyt, gt)
    ok = (rotated_iou(predicted, gt) > IOU_THRESHOLD) & (angle_difference_rad(predicted[:, 2], gt[:, 2]) < ANGLE_THRESHOLD_RAD)
    return bool(ok.any())
