"""A grasping task in miniature, with rules that depend on the object's category.

Four categories of flat shapes, drawn top-down in Cornell's format (640x480 images, positive and
negative rectangles, a point-cloud file), so that ``dataset build`` turns them into the Reasoning
Tuning dataset like the real data:

- ``stick``: a bar. Grasp across it at its middle.
- ``ball``: a disc. Grasp through its centre, at any angle.
- ``hammer``: a handle with a head across one end (a T). Grasp the handle just below the head,
  across the handle.
- ``mug``: a disc with a handle on one side. Grasp across the handle.

For ``hammer`` and ``mug`` the right place is away from the shape's centre, and which part it is
depends on what the object is, which is what the reasoning phase names. The benchmark
``benchmarks/learnability.py`` trains on it.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.dataset.cornell import IMAGE_HEIGHT_PX, IMAGE_WIDTH_PX
from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, write_object_map
from rtgrasp_robot.dataset.synthetic import write_cornell_files
from rtgrasp_robot.geometry.rectangles import GraspRect
from rtgrasp_robot.geometry.transforms import wrap_half_pi

SHAPE_CATEGORIES = ("stick", "ball", "hammer", "mug")
JAW_PX = 20.0
"""Default jaw size of every rectangle, across the closing axis [px]."""
MAX_OFFSET_PX = 110.0
"""Largest distance of a shape's centre from the image centre [px]; with the builder's crop and
rotation the shapes stay inside the 400x400 crops."""


@dataclass(frozen=True)
class Shape:
    """One drawn shape and its grasps.

    Attributes:
        category: One of :data:`SHAPE_CATEGORIES`.
        polygons: Filled polygons in image pixels, each (N, 2) as ``x, y``.
        positives: Grasps that follow the category's rule.
        negatives: Grasps that do not.
        grasp_part: The polygon index of the part the rule grasps.
    """

    category: str
    polygons: tuple[NDArray[np.float64], ...]
    positives: tuple[GraspRect, ...]
    negatives: tuple[GraspRect, ...]
    grasp_part: int


def _xy(point: NDArray[np.float64]) -> tuple[float, float]:
    """A 2D point's coordinates [px]."""
    return float(point[0]), float(point[1])


def _box(cx: float, cy: float, length: float, width: float, axis_rad: float) -> NDArray[np.float64]:
    """Corners of a rectangle whose long side runs along ``axis_rad`` (counter-clockwise on screen)."""
    u = np.array([math.cos(axis_rad), -math.sin(axis_rad)])
    v = np.array([-u[1], u[0]])
    c = np.array([cx, cy])
    return np.array([c + sx * length / 2 * u + sy * width / 2 * v for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))])


def _disc(cx: float, cy: float, radius: float) -> NDArray[np.float64]:
    angles = np.linspace(0, 2 * math.pi, 48, endpoint=False)
    return np.stack([cx + radius * np.cos(angles), cy + radius * np.sin(angles)], 1)


def _across(cx: float, cy: float, axis_rad: float, width: float, jaw_px: float) -> GraspRect:
    """A grasp closing across a part whose long axis is ``axis_rad`` and whose width is ``width``."""
    return GraspRect(cx, cy, wrap_half_pi(axis_rad + math.pi / 2), width + 30.0, jaw_px)


def _along(cx: float, cy: float, axis_rad: float, length: float, jaw_px: float) -> GraspRect:
    return GraspRect(cx, cy, wrap_half_pi(axis_rad), length + 20.0, jaw_px)


def make_shape(category: str, cx: float, cy: float, axis_rad: float, rng: random.Random, *, jaw_px: float = JAW_PX) -> Shape:
    """Draw one shape of ``category`` centred near (cx, cy) [px] with its main axis at ``axis_rad``.

    ``jaw_px`` is the jaw size of every grasp rectangle [px].

    Raises:
        ValueError: Unknown category.
    """
    u = np.array([math.cos(axis_rad), -math.sin(axis_rad)])
    if category == "stick":
        length, width = rng.uniform(150, 220), rng.uniform(24, 40)
        positives = [_across(cx + t * u[0], cy + t * u[1], axis_rad, width, jaw_px) for t in np.linspace(-length / 8, length / 8, 3)]
        negatives = [
            _along(cx, cy, axis_rad, length, jaw_px),
            _across(cx + 0.45 * length * u[0], cy + 0.45 * length * u[1], axis_rad + 0.9, width, jaw_px),
        ]
        return Shape(category, (_box(cx, cy, length, width, axis_rad),), tuple(positives), tuple(negatives), 0)
    if category == "ball":
        radius = rng.uniform(24, 34)
        positives = [
            GraspRect(cx, cy, wrap_half_pi(a), 2 * radius + 30.0, jaw_px) for a in np.arange(-math.pi / 2, math.pi / 2, math.pi / 6)
        ]
        negatives = [GraspRect(cx + 2.2 * radius, cy, 0.0, 2 * radius, jaw_px)]
        return Shape(category, (_disc(cx, cy, radius),), tuple(positives), tuple(negatives), 0)
    if category == "hammer":
        length, width = rng.uniform(150, 200), rng.uniform(20, 28)
        head_length, head_width = rng.uniform(80, 110), rng.uniform(30, 40)
        handle = _box(cx, cy, length, width, axis_rad)
        head_c = np.array([cx, cy]) + (length / 2 + head_width / 2) * u
        head = _box(*_xy(head_c), head_length, head_width, axis_rad + math.pi / 2)
        below_head = [np.array([cx, cy]) + t * u for t in (0.22 * length, 0.30 * length, 0.38 * length)]
        positives = [_across(*_xy(p), axis_rad, width, jaw_px) for p in below_head]
        far_end = np.array([cx, cy]) - 0.4 * length * u
        negatives = [_across(*_xy(far_end), axis_rad, width, jaw_px), _along(*_xy(head_c), axis_rad + math.pi / 2, head_length, jaw_px)]
        return Shape(category, (handle, head), tuple(positives), tuple(negatives), 0)
    if category == "mug":
        radius = rng.uniform(50, 62)
        handle_length, handle_width = rng.uniform(40, 55), rng.uniform(16, 22)
        body = _disc(cx, cy, radius)
        handle_c = np.array([cx, cy]) + (radius + handle_length / 2 - 4) * u
        handle = _box(*_xy(handle_c), handle_length, handle_width, axis_rad)
        positives = [_across(*_xy(handle_c + t * u), axis_rad, handle_width, jaw_px) for t in (-6.0, 0.0, 6.0)]
        negatives = [GraspRect(cx, cy, wrap_half_pi(axis_rad + math.pi / 2), 2 * radius + 20, jaw_px)]
        return Shape(category, (body, handle), tuple(positives), tuple(negatives), 1)
    raise ValueError(f"unknown shape category {category!r}; choose one of: {', '.join(SHAPE_CATEGORIES)}")


def write_shapes_cornell(
    root: Path, *, objects_per_category: int = 12, images_per_object: int = 4, jaw_px: float = JAW_PX, seed: int = 0
) -> list[tuple[str, Shape]]:
    """Write the task under ``root/cornell`` and its object map to ``root/objects.csv``.

    Every object has its own colour and size; each of its images places it somewhere else,
    turned another way, on a slightly different background.

    Args:
        root: Where to write.
        objects_per_category: Distinct objects per category.
        images_per_object: Images of each object.
        jaw_px: Jaw size of every grasp rectangle [px].
        seed: Random seed.

    Returns:
        ``(image_id, shape)`` for every image written.
    """
    rng = random.Random(seed)
    cornell = Path(root) / "cornell"
    written: list[tuple[str, Shape]] = []
    entries: dict[str, ObjectEntry] = {}
    index = 100
    object_id = 0
    for _ in range(objects_per_category):
        for category in SHAPE_CATEGORIES:
            colours = [tuple(rng.randint(30, 225) for _ in range(3)) for _ in range(2)]
            shape_seed = rng.randrange(1 << 30)
            for _ in range(images_per_object):
                image_id = f"{index:04d}"
                r, a = MAX_OFFSET_PX * math.sqrt(rng.random()), rng.uniform(0, 2 * math.pi)
                cx, cy = IMAGE_WIDTH_PX / 2 + r * math.cos(a), IMAGE_HEIGHT_PX / 2 + r * math.sin(a)
                shape = make_shape(category, cx, cy, rng.uniform(-math.pi, math.pi), random.Random(shape_seed), jaw_px=jaw_px)
                background = rng.randint(170, 235)
                image = np.full((IMAGE_HEIGHT_PX, IMAGE_WIDTH_PX, 3), background, np.uint8)
                mask = np.zeros((IMAGE_HEIGHT_PX, IMAGE_WIDTH_PX), np.uint8)
                for k, polygon in enumerate(shape.polygons):
                    points = np.round(polygon).astype(np.int32)
                    cv2.fillPoly(image, [points], colours[min(k, 1)], cv2.LINE_AA)
                    cv2.fillPoly(mask, [points], 1)
                folder = cornell / f"{1 + (index - 100) // 100:02d}"
                write_cornell_files(folder, image_id, image, list(shape.positives), list(shape.negatives), mask)
                entries[image_id] = ObjectEntry(f"{category}-{object_id:03d}", category)
                written.append((image_id, shape))
                index += 1
            object_id += 1
    write_object_map(Path(root) / "objects.csv", entries)
    return written
