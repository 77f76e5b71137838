"""Reading the Cornell Grasp dataset in its original layout.

The root holds folders ``01`` to ``10``; each holds, per image ``XXXX``:
``pcdXXXXr.png`` (the RGB image, 640x480), ``pcdXXXXcpos.txt`` and ``pcdXXXXcneg.txt``
(positive and negative grasp rectangles, four ``x y`` lines each, see
:mod:`rtgrasp_robot.geometry.rectangles`) and ``pcdXXXX.txt`` (the point cloud, in PCD ASCII:
a header, then ``x y z rgb index`` per point, ``index`` being ``row * 640 + col``).
Rectangles with a NaN coordinate are skipped and counted.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.answer.feedback import FailureKind
from rtgrasp_robot.config.inputs import read_number_table, read_text
from rtgrasp_robot.dataset.negative_kinds import read_negative_kinds
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.geometry.rectangles import GraspRect

if TYPE_CHECKING:
    from rtgrasp_robot.geometry.calibration_file import Intrinsics

IMAGE_WIDTH_PX = 640
IMAGE_HEIGHT_PX = 480
FIRST_IMAGE_ID = 100
"""Cornell's first image id: folder ``01`` holds 0100-0199."""
LAST_IMAGE_ID = 9999
_RGB = re.compile(r"^pcd(\d{4})r\.png$")


@dataclass(frozen=True)
class CornellImage:
    """One Cornell image and its grasps.

    Attributes:
        image_id: The four-digit id, e.g. ``"0123"``.
        rgb_path: The colour image.
        positives: Positive grasp rectangles.
        negatives: Negative grasp rectangles.
        pcd_path: The point-cloud file, if present.
        negative_kinds: Why each negative fails, in their order, where the tree says
            (:mod:`~rtgrasp_robot.dataset.negative_kinds`: ``dataset sim`` trees); ``None`` otherwise.
        object_box_px: The object's pixel box ``(u_min, v_min, u_max, v_max)`` where the tree
            says (``pcdXXXXbox.txt``, which ``dataset sim`` writes from the rendered depth); ``None``
            otherwise [px].
    """

    image_id: str
    rgb_path: Path
    positives: tuple[GraspRect, ...]
    negatives: tuple[GraspRect, ...]
    pcd_path: Path | None
    negative_kinds: tuple[FailureKind, ...] | None = None
    object_box_px: tuple[float, float, float, float] | None = None


BOX_SUFFIX = "box.txt"
"""``pcdXXXXbox.txt``: one line ``u_min v_min u_max v_max``, the object's pixel box [px]."""


def write_object_box(path: Path, box_px: tuple[float, float, float, float]) -> None:
    """Write an image's object box (``pcdXXXXbox.txt``) [px]."""
    path.write_text(" ".join(f"{value:.1f}" for value in box_px) + "\n")


def read_object_box(path: Path) -> tuple[float, float, float, float] | None:
    """An image's object box, or ``None`` where the file is absent [px].

    Raises:
        ConfigError: The file is not four finite numbers with min <= max.
    """
    if not path.is_file():
        return None
    try:
        values = tuple(float(v) for v in path.read_text().split())
    except ValueError:
        values = ()
    if len(values) != 4 or not all(math.isfinite(v) for v in values) or values[0] > values[2] or values[1] > values[3]:
        raise ConfigError(
            str(path), "", "expected one line 'u_min v_min u_max v_max' in pixels; rewrite it with `dataset sim` or delete it"
        )
    return values[0], values[1], values[2], values[3]


@dataclass
class CornellReport:
    """What the loader found.

    Attributes:
        images: Images with at least one positive rectangle.
        positives: Positive rectangles kept.
        negatives: Negative rectangles kept.
        skipped_nan: Rectangles skipped for a NaN coordinate.
        skipped_images: Image ids skipped (no rectangle file or no valid positive), with why.
    """

    images: int = 0
    positives: int = 0
    negatives: int = 0
    skipped_nan: int = 0
    skipped_images: dict[str, str] = field(default_factory=dict)

    def summary(self, objects: int | None = None) -> str:
        """One line for the terminal."""
        objects_text = f", {objects} objects" if objects is not None else ""
        return (
            f"Cornell: {self.images} images{objects_text}, {self.positives} positive and {self.negatives} negative grasps; "
            f"skipped {self.skipped_nan} rectangles with NaN and {len(self.skipped_images)} images"
        )


def read_rectangles(path: Path) -> tuple[list[GraspRect], int]:
    """Read a rectangle file; returns the rectangles and how many had a NaN.

    Raises:
        ConfigError: The file is not a multiple of four ``x y`` lines.
    """
    rows = []
    for number, line in enumerate(read_text(path, "rectangle file").splitlines(), start=1):
        if not line.strip():
            continue
        parts = line.split()
        if len(parts) != 2:
            raise ConfigError(str(path), f"line {number}", f"expected 'x y', got {line!r}")
        try:
            rows.append((float(parts[0]), float(parts[1])))
        except ValueError:
            raise ConfigError(str(path), f"line {number}", f"not numbers: {line!r}") from None
    if len(rows) % 4:
        raise ConfigError(str(path), "", f"{len(rows)} vertices is not a multiple of 4")
    rects, nan = [], 0
    for k in range(0, len(rows), 4):
        vertices = np.array(rows[k : k + 4])
        if not np.all(np.isfinite(vertices)):
            nan += 1
            continue
        rects.append(GraspRect.from_vertices(vertices))
    return rects, nan


def load_cornell(root: Path) -> tuple[list[CornellImage], CornellReport]:
    """Find every image of a Cornell tree.

    Args:
        root: The folder holding ``01`` ... ``10``.

    Returns:
        The images, sorted by id, and the loader's report.

    Raises:
        ConfigError: The folder is missing or holds no Cornell image.
    """
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(str(root), "", "the Cornell folder does not exist; pass the folder that holds 01 ... 10")
    report = CornellReport()
    images = []
    for rgb in sorted(root.glob("[0-9][0-9]/pcd*r.png")):
        match = _RGB.match(rgb.name)
        if not match:
            continue
        image_id = match.group(1)
        pos_path = rgb.with_name(f"pcd{image_id}cpos.txt")
        if not pos_path.is_file():
            report.skipped_images[image_id] = "no cpos.txt"
            continue
        positives, nan_pos = read_rectangles(pos_path)
        neg_path = rgb.with_name(f"pcd{image_id}cneg.txt")
        negatives, nan_neg = read_rectangles(neg_path) if neg_path.is_file() else ([], 0)
        report.skipped_nan += nan_pos + nan_neg
        if not positives:
            report.skipped_images[image_id] = "no valid positive rectangle"
            continue
        pcd = rgb.with_name(f"pcd{image_id}.txt")
        kinds = read_negative_kinds(neg_path, len(negatives) + nan_neg) if neg_path.is_file() else None
        kinds = None if nan_neg else kinds  # the kinds of rectangles skipped for a NaN cannot be told apart
        box = read_object_box(rgb.with_name(f"pcd{image_id}{BOX_SUFFIX}"))
        images.append(CornellImage(image_id, rgb, tuple(positives), tuple(negatives), pcd if pcd.is_file() else None, kinds, box))
        report.images += 1
        report.positives += len(positives)
        report.negatives += len(negatives)
    if not images:
        raise ConfigError(str(root), "", "no Cornell image found (expected 01/pcd0100r.png and its pcd0100cpos.txt, ...)")
    return images, report


def read_depth(pcd_path: Path) -> NDArray[np.float32]:
    """Depth image (480, 640) from a Cornell point-cloud file: each point's z at its pixel index
    (the PCD's units, millimetres in Cornell), NaN where no point.

    Raises:
        ConfigError: The file is missing, binary, has no DATA section, or its points are not
            rows of five numbers (x y z rgb index).
    """
    depth = np.full(IMAGE_HEIGHT_PX * IMAGE_WIDTH_PX, np.nan, dtype=np.float32)
    lines = read_text(pcd_path, "point cloud").splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.startswith("DATA")) + 1
    except StopIteration:
        raise ConfigError(str(pcd_path), "", "not a PCD file: no DATA line") from None
    if lines[start - 1].split()[1:2] not in ([], ["ascii"]):
        raise ConfigError(
            str(pcd_path), f"line {start}", f"only ASCII point clouds are read, not {lines[start - 1].strip()!r}; save it as 'DATA ascii'"
        )
    data = read_number_table("\n".join(lines[start:]), str(pcd_path), min_columns=5, first_line=start + 1, what="point cloud")
    if len(data):
        index = data[:, 4].astype(int)
        ok = (index >= 0) & (index < depth.size)
        depth[index[ok]] = data[ok, 2]
    return depth.reshape(IMAGE_HEIGHT_PX, IMAGE_WIDTH_PX)


def write_point_cloud(path: Path, depth_m: np.ndarray, k: Intrinsics) -> None:
    """Write measured depth as Cornell's point cloud: ``x y z rgb index``, whole mm (the depth is
    measured to the mm), camera frame, no colour; ``k`` are the image's intrinsics."""
    v, u = np.nonzero(depth_m > 0)
    z_mm = depth_m[v, u].astype(np.float64) * 1000.0
    x_mm, y_mm = (u - k.cx_px) / k.fx_px * z_mm, (v - k.cy_px) / k.fy_px * z_mm
    rows = np.round(np.column_stack([x_mm, y_mm, z_mm, v * IMAGE_WIDTH_PX + u])).astype(np.int64).tolist()
    header = [
        "# .PCD v.7 - Point Cloud Data file format",
        "FIELDS x y z rgb index",
        "SIZE 4 4 4 4 4",
        "TYPE F F F F U",
        "COUNT 1 1 1 1 1",
        f"WIDTH {len(u)}",
        "HEIGHT 1",
        f"POINTS {len(u)}",
        "DATA ascii",
    ]
    with open(path, "w", encoding="ascii") as handle:
        handle.write("\n".join(header) + "\n")
        handle.write("".join(f"{x} {y} {z} 0 {index}\n" for x, y, z, index in rows))


def prepare_tree_output(out: Path, force: bool, *, manifest_format: str, verb: str) -> None:
    """Refuse an output that is a file, or a non-empty folder; with ``force``, empty one that
    ``verb`` wrote (its manifest says ``manifest_format``) of what it wrote: the two-digit image
    folders, ``objects.csv`` and ``manifest.json``. Linked folders (a merged tree) are unlinked,
    never followed.

    Raises:
        ConfigError: What is wrong with it and what to do.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(str(out), "--out", "is a file; give a folder")
    if not out.exists() or not any(out.iterdir()):
        return
    if not force:
        raise ConfigError(str(out), "--out", "the folder is not empty; choose a new one, or pass --force to replace the dataset in it")
    try:
        manifest = json.loads((out / "manifest.json").read_text())
    except (OSError, ValueError):
        manifest = None
    if not (isinstance(manifest, dict) and manifest.get("format") == manifest_format):
        raise ConfigError(str(out), "--out", f"the folder is not empty and holds no `{verb}` output; --force replaces only that")
    for child in out.iterdir():
        if child.is_dir() and not child.is_symlink() and len(child.name) == 2 and child.name.isdigit():
            shutil.rmtree(child)
        elif child.name in ("objects.csv", "manifest.json"):
            child.unlink()
