"""Augmentation by rotation, zoom and random crop to 400x400, with rectangles moved exactly.

One affine map takes source pixels to the crop: rotate by ``angle`` and scale by ``zoom`` about
the image centre, then shift so that a randomly offset window lands on the 400x400 output. The
same map moves every rectangle vertex; the rectangle is re-read from its moved vertices
(:meth:`GraspRect.from_vertices`), and rectangles with a vertex outside the crop are dropped.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.geometry.rectangles import GraspRect

CROP_PX = 400


@dataclass(frozen=True, kw_only=True)
class AugmentSettings:
    """Ranges of the random augmentation."""

    max_rotation_rad: float = math.pi
    zoom_range: tuple[float, float] = (0.8, 1.2)
    max_shift_px: float = 50.0


def affine(
    angle_rad: float, zoom: float, shift_px: tuple[float, float], source_size: tuple[int, int], crop_px: int = CROP_PX
) -> NDArray[np.float64]:
    """The 2x3 map from source pixels to crop pixels.

    Args:
        angle_rad: Rotation, counter-clockwise on screen [rad].
        zoom: Scale factor.
        shift_px: Offset of the crop window's centre from the image centre, in crop pixels.
        source_size: ``(width, height)`` of the source [px].
        crop_px: Output size [px].
    """
    w, h = source_size
    m = np.asarray(cv2.getRotationMatrix2D((w / 2, h / 2), math.degrees(angle_rad), zoom), dtype=np.float64)
    m[0, 2] += crop_px / 2 - w / 2 - shift_px[0]
    m[1, 2] += crop_px / 2 - h / 2 - shift_px[1]
    return m


def transform_rects(rects: list[GraspRect], m: NDArray, crop_px: int = CROP_PX) -> list[GraspRect]:
    """Move rectangles by ``m``; drop those with a vertex outside the crop."""
    out = []
    for rect in rects:
        v = rect.vertices() @ m[:, :2].T + m[:, 2]
        if np.all((v >= 0) & (v <= crop_px - 1)):
            out.append(GraspRect.from_vertices(v))
    return out


def augment(
    image: NDArray, rects: list[GraspRect], rng: random.Random, settings: AugmentSettings
) -> tuple[NDArray, list[GraspRect], NDArray]:
    """One random augmentation of an image and its rectangles.

    Returns:
        The 400x400 image, the rectangles that stay inside it, and the affine map used.
    """
    angle = rng.uniform(-settings.max_rotation_rad, settings.max_rotation_rad)
    zoom = rng.uniform(*settings.zoom_range)
    shift = (rng.uniform(-settings.max_shift_px, settings.max_shift_px), rng.uniform(-settings.max_shift_px, settings.max_shift_px))
    m = affine(angle, zoom, shift, (image.shape[1], image.shape[0]))
    out = cv2.warpAffine(image, m, (CROP_PX, CROP_PX), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return out, transform_rects(rects, m), m
