"""GR-ConvNet's input image and its maps, both ways: from grasp rectangles (training targets) and
to one grasp (the peak of the quality map).

The square crop is resized to the network's ``input_px`` (224 for the paper's 400x400 crop);
pixel centres map as OpenCV's resize maps them, ``u_in = (u_crop + 0.5) * input_px / crop_px -
0.5``. Angles are unchanged by that uniform scaling; widths scale with it.

Targets follow the reference implementation: inside the middle third of each positive rectangle
(a third of its opening width along the closing axis, its whole jaw size across) the quality is
1, the angle maps hold cos 2θ and sin 2θ, and the width map holds the opening width divided by
:data:`WIDTH_SCALE_PX`, clipped to [0, 1]; elsewhere all four are 0. Where rectangles overlap, the
one listed last wins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.geometry.rectangles import rect_polygons
from rtgrasp_robot.geometry.transforms import wrap_half_pi

WIDTH_SCALE_PX = 150.0
"""The opening width [input px] that a width-map value of 1 stands for."""
QUALITY_SIGMA_PX = 2.0
"""Gaussian filter of the quality map before its peak is taken [input px], as in the paper."""
ANGLE_WIDTH_SIGMA_PX = 1.0
"""Gaussian filter of the cos 2θ, sin 2θ and width maps [input px]."""
_SUBPIXEL_BITS = 4


def crop_to_input_px(value_px: NDArray | float, crop_px: int, input_px: int) -> NDArray | float:
    """A crop pixel coordinate in input pixels."""
    return (np.asarray(value_px, dtype=float) + 0.5) * input_px / crop_px - 0.5


def input_to_crop_px(value_px: NDArray | float, crop_px: int, input_px: int) -> NDArray | float:
    """An input pixel coordinate in crop pixels."""
    return (np.asarray(value_px, dtype=float) + 0.5) * crop_px / input_px - 0.5


def network_input(color_rgb: NDArray[np.uint8], depth_m: NDArray[np.float32], input_px: int) -> NDArray[np.float32]:
    """The network's (4, input_px, input_px) input from a square crop.

    Depth [m] is made relative, as in the reference: invalid pixels (0, NaN) take the median of
    the valid ones, the image is resized, its mean is subtracted and it is clipped to [-1, 1] m.
    Colour is scaled to [0, 1] and its mean subtracted.

    Args:
        color_rgb: (h, w, 3) uint8.
        depth_m: (h, w) depth [m], 0 where invalid.
        input_px: The network's input size [px].

    Raises:
        ValueError: The crop is not square, or depth and colour differ in size.
    """
    h, w = depth_m.shape
    if h != w or color_rgb.shape[:2] != (h, w):
        raise ValueError(f"need a square crop with depth aligned to colour, got colour {color_rgb.shape[:2]} and depth {depth_m.shape}")
    depth = np.asarray(depth_m, dtype=np.float32)
    valid = np.isfinite(depth) & (depth > 0)
    depth = np.where(valid, depth, np.median(depth[valid]) if valid.any() else 0.0).astype(np.float32)
    depth = np.asarray(cv2.resize(depth, (input_px, input_px), interpolation=cv2.INTER_AREA), dtype=np.float32)
    depth = np.clip(depth - depth.mean(), -1.0, 1.0)
    rgb = cv2.resize(color_rgb, (input_px, input_px), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
    rgb -= rgb.mean()
    return np.concatenate([depth[None], rgb.transpose(2, 0, 1)]).astype(np.float32)


def target_maps(rects_crop_px: NDArray, crop_px: int, input_px: int) -> NDArray[np.float32]:
    """The training targets of a crop's positive rectangles: (4, input_px, input_px) maps of
    quality, cos 2θ, sin 2θ and width / :data:`WIDTH_SCALE_PX`.

    Args:
        rects_crop_px: (N, 5) rows ``[x, y, theta_rad, w, h]`` in crop pixels.
        crop_px: The crop's side [px].
        input_px: The network's input size [px].
    """
    maps = np.zeros((4, input_px, input_px), np.float32)
    rects = np.asarray(rects_crop_px, dtype=float).reshape(-1, 5)
    scale = input_px / crop_px
    for x, y, theta, w, h in rects:
        centre = np.asarray(crop_to_input_px(np.array([x, y]), crop_px, input_px))
        middle = np.array([[centre[0], centre[1], theta, w * scale / 3, h * scale]])
        mask = np.zeros((input_px, input_px), np.uint8)
        vertices = np.round(rect_polygons(middle)[0] * (1 << _SUBPIXEL_BITS)).astype(np.int32)
        cv2.fillPoly(mask, [vertices], 1, lineType=cv2.LINE_8, shift=_SUBPIXEL_BITS)
        inside = mask.astype(bool)
        maps[0][inside] = 1.0
        maps[1][inside] = math.cos(2 * theta)
        maps[2][inside] = math.sin(2 * theta)
        maps[3][inside] = min(w * scale / WIDTH_SCALE_PX, 1.0)
    return maps


@dataclass(frozen=True)
class Peak:
    """The grasp at the peak of the quality map, in crop pixels.

    Attributes:
        u_px: Column in the crop [px].
        v_px: Row in the crop [px].
        theta_rad: Closing-axis angle, counter-clockwise on screen, in [-pi/2, pi/2) [rad].
        width_px: Predicted opening width in the crop [px].
        quality: The filtered quality at the peak (1 is a sure grasp).
    """

    u_px: float
    v_px: float
    theta_rad: float
    width_px: float
    quality: float


def decode_peak(maps: NDArray, crop_px: int) -> Peak:
    """The grasp at the peak of the Gaussian-filtered quality map.

    The angle comes from the filtered cos 2θ and sin 2θ maps at the peak (filtering the vectors,
    not the angles, so that the wrap at ±π/2 does not blur into 0).

    Args:
        maps: (4, n, n) network output, channels quality, cos 2θ, sin 2θ, width.
        crop_px: The crop's side [px].
    """
    quality, cos2, sin2, width = (np.asarray(m, dtype=np.float32) for m in maps)
    n = quality.shape[0]
    quality = np.asarray(cv2.GaussianBlur(quality, (0, 0), QUALITY_SIGMA_PX), dtype=np.float32)
    row, col = np.unravel_index(int(np.argmax(quality)), quality.shape)
    cos_at, sin_at, width_at = (float(cv2.GaussianBlur(m, (0, 0), ANGLE_WIDTH_SIGMA_PX)[row, col]) for m in (cos2, sin2, width))
    theta = wrap_half_pi(0.5 * math.atan2(sin_at, cos_at))
    u, v = (float(np.clip(input_to_crop_px(float(c), crop_px, n), 0.0, crop_px - 1)) for c in (col, row))
    return Peak(u, v, theta, max(width_at, 0.0) * WIDTH_SCALE_PX * crop_px / n, float(quality[row, col]))
