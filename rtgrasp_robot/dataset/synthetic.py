"""A synthetic Cornell tree in the exact original format, for tests and demos.

Each image shows one simple object (an ellipse or a rotated bar) on a plain background;
its positive rectangles cross the object's narrow axis and its negative ones lie along the
long axis. Some rectangles are written with NaN, as in the real data, and counted by the loader.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from rtgrasp_robot.dataset.cornell import IMAGE_HEIGHT_PX, IMAGE_WIDTH_PX
from rtgrasp_robot.geometry.rectangles import GraspRect
from rtgrasp_robot.geometry.transforms import wrap_half_pi

CATEGORIES = ("mug", "screwdriver", "banana", "box", "bottle")


@dataclass(frozen=True)
class SyntheticImage:
    """What the generator wrote for one image (the ground truth the loader must return)."""

    image_id: str
    object_id: int
    category: str
    positives: tuple[GraspRect, ...]
    negatives: tuple[GraspRect, ...]
    nan_rectangles: int


def _write_rects(path: Path, rects: list[GraspRect], nan: int) -> None:
    lines = []
    for rect in rects:
        lines += [f"{x:.6f} {y:.6f}" for x, y in rect.vertices()]
    for _ in range(nan):
        lines += ["NaN NaN", "100.0 100.0", "110.0 100.0", "110.0 110.0"]
    path.write_text("\n".join(lines) + "\n")


def write_synthetic_cornell(root: Path, *, objects: int = 6, images_per_object: int = 3, seed: int = 0) -> list[SyntheticImage]:
    """Write a synthetic tree under ``root`` (folders ``01``...; ids numbered consecutively).

    Args:
        root: Where to write.
        objects: Distinct objects; consecutive images show the same object, as in Cornell.
        images_per_object: Poses of each object.
        seed: Random seed.

    Returns:
        The ground truth of every image written.
    """
    rng = random.Random(seed)
    written = []
    image_index = 100
    for object_id in range(objects):
        category = CATEGORIES[object_id % len(CATEGORIES)]
        colour = tuple(int(c) for c in np.array(rng.sample(range(40, 230), 3)))
        length, width = rng.uniform(120, 220), rng.uniform(35, 60)
        for _ in range(images_per_object):
            image_id = f"{image_index:04d}"
            folder = Path(root) / f"{1 + (image_index - 100) // 100:02d}"
            folder.mkdir(parents=True, exist_ok=True)
            cx, cy = rng.uniform(260, 380), rng.uniform(190, 290)
            axis = rng.uniform(-math.pi / 2, math.pi / 2)
            image = np.full((IMAGE_HEIGHT_PX, IMAGE_WIDTH_PX, 3), 200 + object_id, np.uint8)
            box = ((cx, cy), (length, width), -math.degrees(axis))
            corners = cv2.boxPoints(box).astype(np.int32)
            cv2.fillConvexPoly(image, corners, colour)
            mask = np.zeros((IMAGE_HEIGHT_PX, IMAGE_WIDTH_PX), np.uint8)
            cv2.fillConvexPoly(mask, corners, 1)
            across = axis + math.pi / 2
            positives = [
                GraspRect(cx + t * math.cos(axis), cy - t * math.sin(axis), wrap_half_pi(across), width + 30, 20.0)
                for t in np.linspace(-length / 3, length / 3, rng.randint(2, 4))
            ]
            negatives = [GraspRect(cx, cy, wrap_half_pi(axis), length + 20, 20.0)]
            nan = rng.randint(0, 1)
            write_cornell_files(folder, image_id, image, positives, negatives, mask, nan_rectangles=nan)
            written.append(SyntheticImage(image_id, object_id, category, tuple(positives), tuple(negatives), nan))
            image_index += 1
    return written


def write_cornell_files(
    folder: Path,
    image_id: str,
    image: np.ndarray,
    positives: list[GraspRect],
    negatives: list[GraspRect],
    mask: np.ndarray,
    *,
    nan_rectangles: int = 0,
) -> None:
    """Write one Cornell image: ``pcdNNNNr.png``, ``cpos``/``cneg`` rectangles and a point cloud.

    Args:
        folder: The Cornell folder (created if needed).
        image_id: The four-digit id.
        image: BGR image, 640x480.
        positives: Good grasps [px].
        negatives: Bad grasps [px].
        mask: Object pixels (non-zero), 640x480; the point cloud samples them.
        nan_rectangles: Positive rectangles to write with a NaN vertex, as the real data has.
    """
    folder.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(folder / f"pcd{image_id}r.png"), image)
    _write_rects(folder / f"pcd{image_id}cpos.txt", positives, nan_rectangles)
    _write_rects(folder / f"pcd{image_id}cneg.txt", negatives, 0)
    rows, cols = np.nonzero(mask[::8, ::8])
    rows, cols = rows * 8, cols * 8
    lines = [
        "# .PCD v.7 - Point Cloud Data file format",
        "FIELDS x y z rgb index",
        "SIZE 4 4 4 4 4",
        "TYPE F F F F U",
        "COUNT 1 1 1 1 1",
        f"WIDTH {len(rows)}",
        "HEIGHT 1",
        f"POINTS {len(rows)}",
        "DATA ascii",
    ]
    lines += [f"{c * 0.5:.3f} {r * 0.5:.3f} {1200.0 - 40.0:.1f} 4.2108e+06 {r * IMAGE_WIDTH_PX + c}" for r, c in zip(rows, cols)]
    (folder / f"pcd{image_id}.txt").write_text("\n".join(lines) + "\n")
