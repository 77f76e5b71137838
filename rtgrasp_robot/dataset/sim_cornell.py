"""``rtgrasp-robot dataset sim``: a Cornell-layout tree rendered by the simulated workcell.

Output folder::

    01/pcd0100r.png ...          640x480 colour images, centred on the workcell crop's centre
    01/pcd0100cpos.txt ...       positive rectangles (Cornell's four vertices each)
    01/pcd0100cneg.txt ...       negative rectangles
    01/pcd0100cneg_kinds.txt ... why each negative fails, one kind a line (dataset/negative_kinds.py)
    01/pcd0100.txt ...           with depth: the measured depth as a point cloud (PCD ASCII,
                                 x y z in mm in the camera frame, one point per valid pixel)
    objects.csv                  the object map: image_id,object_id,category
    manifest.json                settings, inputs' hashes, every object's spec and every image's
                                 placement and rendering options

``dataset build DIR --object-map DIR/objects.csv`` reads it as it reads Cornell. Every object, and
every image of it, draws from its own generator seeded by the seed and its index, so the output
does not depend on the number of workers.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import asdict, dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from rtgrasp_robot.answer.feedback import FailureKind
from rtgrasp_robot.cameras.sim.config_sim import SimCameraConfig
from rtgrasp_robot.cameras.sim.sim_camera import add_realism
from rtgrasp_robot.config.loader import to_plain
from rtgrasp_robot.dataset.cornell import (
    BOX_SUFFIX,
    FIRST_IMAGE_ID,
    LAST_IMAGE_ID,
    prepare_tree_output,
    write_object_box,
    write_point_cloud,
)
from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, write_object_map
from rtgrasp_robot.dataset.negative_kinds import write_negative_kinds
from rtgrasp_robot.dataset.sim_catalogue import make_object
from rtgrasp_robot.dataset.sim_generators import SimObject
from rtgrasp_robot.dataset.sim_grasps import ObjectGrasps, centre_depth_m, grasp_rect, object_grasps
from rtgrasp_robot.dataset.sim_held_out import HELD_OUT_TOLERANCE_M, HeldOut
from rtgrasp_robot.dataset.sim_render import SceneRenderer, Window, table_depth_m
from rtgrasp_robot.errors import ConfigError, RtGraspError
from rtgrasp_robot.geometry.calibration_file import Calibration, CropConfig
from rtgrasp_robot.geometry.rectangles import GraspRect
from rtgrasp_robot.geometry.transforms import invert
from rtgrasp_robot.objects.object_set import ObjectSpec, Placement

MANIFEST_FORMAT = "rtgrasp-sim-cornell/1"
MAX_DRAWS = 200
"""Candidates drawn for one object before giving up (held out, or no grasp the hand can make)."""
PLACEMENT_HALF_M = 0.12
"""Objects stand within this of the table's centre in x and y, as ``household.yaml``'s do [m]."""
OCCLUDED_M = 0.008
"""A rectangle whose centre the camera sees farther than this from the grasped surface is
dropped: something else hides it [m]."""
OBJECT_ABOVE_TABLE_M = 0.003
"""Pixels this much nearer than the empty table show the object (for its size in the crop) [m]."""


@dataclass(frozen=True, kw_only=True)
class RealismRanges:
    """Ranges the sim camera's realism options are drawn from, per image."""

    depth_noise_m: tuple[float, float] = (0.0, 0.004)
    edge_holes_probability: float = 0.5
    edge_jump_m: tuple[float, float] = (0.006, 0.02)
    light_variation: tuple[float, float] = (0.0, 0.3)
    texture_variation: tuple[float, float] = (0.0, 8.0)
    table_rgb_jitter: float = 0.04


@dataclass(frozen=True, kw_only=True)
class SimSettings:
    """What ``dataset sim`` writes."""

    families: tuple[str, ...]
    objects_per_family: int = 20
    images_per_object: int = 6
    seed: int = 0
    depth: bool = False
    workers: int = 1
    realism: RealismRanges = field(default_factory=RealismRanges)


@dataclass(frozen=True)
class SimInputs:
    """The workcell the images are rendered in.

    Attributes:
        window: The 640x480 window of the camera's frame.
        crop: The workcell's crop, in the full frame.
        base_T_table: Table pose [m].
        base_T_tcp: Where the hand waits at the capture (the home pose) [m].
        held_out: The objects to keep out (``household.yaml``'s).
        calibration: The full-frame calibration.
    """

    window: Window
    crop: CropConfig
    base_T_table: np.ndarray
    base_T_tcp: np.ndarray
    held_out: tuple[ObjectSpec, ...]
    calibration: Calibration


@dataclass(frozen=True)
class ObjectTask:
    """One object to generate and render."""

    index: int
    family: str
    object_id: str
    first_image: int


def _seed(*parts: object) -> int:
    return int.from_bytes(hashlib.sha256("/".join(str(p) for p in parts).encode()).digest()[:8], "little")


def plan_objects(settings: SimSettings) -> list[ObjectTask]:
    """Every object of the run, with its id and first image id, in order.

    Raises:
        ConfigError: More images than Cornell's four-digit ids hold.
    """
    tasks = []
    for f, family in enumerate(settings.families):
        for k in range(settings.objects_per_family):
            index = f * settings.objects_per_family + k
            tasks.append(ObjectTask(index, family, f"{family}_{k:03d}", FIRST_IMAGE_ID + index * settings.images_per_object))
    images = len(tasks) * settings.images_per_object
    if FIRST_IMAGE_ID + images - 1 > LAST_IMAGE_ID:
        raise ConfigError(
            "<command line>",
            "--objects-per-category",
            f"{images} images do not fit Cornell's four-digit ids "
            f"(at most {LAST_IMAGE_ID - FIRST_IMAGE_ID + 1}); ask for fewer objects or images",
        )
    return tasks


def draw_object(task: ObjectTask, seed: int, held_out: HeldOut) -> tuple[SimObject, ObjectGrasps, int, tuple[str, float]]:
    """Draw an object until it is no held-out object and the hand can grasp it by its rule.

    Returns:
        The object, its grasps, how many candidates were drawn, and the nearest held-out
        object with its distance [m].

    Raises:
        RtGraspError: :data:`MAX_DRAWS` candidates failed.
    """
    rng = np.random.default_rng(_seed(seed, task.family, task.index))
    for draws in range(1, MAX_DRAWS + 1):
        obj = make_object(task.family, task.object_id, rng)
        nearest = held_out.nearest(obj.spec)
        if nearest[1] <= held_out.tolerance_m:
            continue
        grasps = object_grasps(obj, rng)
        if grasps.positives:
            return obj, grasps, draws, nearest
    raise RtGraspError(f"no {task.family} object in {MAX_DRAWS} draws was both new and graspable; this is a bug in its generator")


def draw_realism(rng: np.random.Generator, ranges: RealismRanges) -> SimCameraConfig:
    """One image's sensor-realism options, drawn within ``ranges``."""
    return SimCameraConfig(
        depth_noise_m=round(float(rng.uniform(*ranges.depth_noise_m)), 5),
        edge_holes=bool(rng.random() < ranges.edge_holes_probability),
        edge_jump_m=round(float(rng.uniform(*ranges.edge_jump_m)), 4),
        light_variation=round(float(rng.uniform(*ranges.light_variation)), 3),
        texture_variation=round(float(rng.uniform(*ranges.texture_variation)), 2),
        seed=int(rng.integers(2**31)),
    )


def _write_rects(path: Path, rects: list[GraspRect]) -> None:
    path.write_text("".join(f"{x:.3f} {y:.3f}\n" for rect in rects for x, y in rect.vertices()))


def _object_box_px(depth_m: np.ndarray, table_m: np.ndarray) -> tuple[float, float, float, float] | None:
    """The box of the pixels that stand above the table in a clean render [px]; ``None``: none does."""
    mask = (depth_m > 0) & (depth_m < table_m - OBJECT_ABOVE_TABLE_M)
    if not mask.any():
        return None
    v, u = np.nonzero(mask)
    return float(u.min()), float(v.min()), float(u.max()), float(v.max())


def _extent_px(depth_m: np.ndarray, table_m: np.ndarray, crop_origin: tuple[int, int], crop: CropConfig) -> int:
    """The object's larger bounding-box side within the workcell crop [px] (0: not in it)."""
    u0, v0 = crop_origin
    window = (slice(v0, v0 + crop.height_px), slice(u0, u0 + crop.width_px))
    mask = (depth_m[window] > 0) & (depth_m[window] < table_m[window] - OBJECT_ABOVE_TABLE_M)
    if not mask.any():
        return 0
    v, u = np.nonzero(mask)
    return int(max(np.ptp(u), np.ptp(v)) + 1)


_INPUTS: SimInputs | None = None
_HELD_OUT: HeldOut | None = None


def _start_worker(inputs: SimInputs) -> None:
    global _INPUTS, _HELD_OUT
    _INPUTS, _HELD_OUT = inputs, HeldOut(inputs.held_out)


def render_object(job: tuple[ObjectTask, SimSettings, str]) -> dict[str, Any]:
    """Generate one object and write its images (run in a worker).

    Returns:
        The object's manifest entry.
    """
    task, settings, out = job
    if _INPUTS is None or _HELD_OUT is None:
        raise RuntimeError("start the worker with _start_worker first")
    inputs = _INPUTS
    obj, grasps, draws, nearest = draw_object(task, settings.seed, _HELD_OUT)
    rng = np.random.default_rng(_seed(settings.seed, task.family, task.index, "images"))
    base_rgb = np.array([0.74, 0.64, 0.50])
    red, green, blue = np.round(np.clip(base_rgb + rng.uniform(-1, 1, 3) * settings.realism.table_rgb_jitter, 0, 1), 3).tolist()
    table_rgba = (red, green, blue, 1.0)
    renderer = SceneRenderer(inputs.window.calibration, inputs.base_T_table, inputs.base_T_tcp)
    renderer.load(obj.spec, table_rgba)
    camera_T_base = invert(inputs.window.calibration.base_T_camera)
    table_m = table_depth_m(inputs.window.calibration, float(inputs.base_T_table[2, 3]))
    crop_origin = inputs.window.crop_in_window(inputs.crop)
    images = []
    try:
        for k in range(settings.images_per_object):
            image_id = f"{task.first_image + k:04d}"
            placement = Placement(
                x=round(float(rng.uniform(-PLACEMENT_HALF_M, PLACEMENT_HALF_M)), 4),
                y=round(float(rng.uniform(-PLACEMENT_HALF_M, PLACEMENT_HALF_M)), 4),
                yaw=round(float(rng.uniform(-math.pi, math.pi)), 4),
            )
            clean, base_T_object = renderer.render(placement)
            realism = draw_realism(rng, settings.realism)
            frame = add_realism(clean, realism, np.random.default_rng(realism.seed))
            positives, negatives, kinds = image_rects_with_kinds(grasps, clean.depth_m, base_T_object, camera_T_base, inputs.window)
            folder = Path(out) / f"{int(image_id) // 100:02d}"
            folder.mkdir(exist_ok=True)
            cv2.imwrite(str(folder / f"pcd{image_id}r.png"), frame.color_rgb[:, :, ::-1])
            _write_rects(folder / f"pcd{image_id}cpos.txt", positives)
            _write_rects(folder / f"pcd{image_id}cneg.txt", negatives)
            write_negative_kinds(folder / f"pcd{image_id}cneg.txt", kinds)
            if (box := _object_box_px(clean.depth_m, table_m)) is not None:
                write_object_box(folder / f"pcd{image_id}{BOX_SUFFIX}", box)
            if settings.depth:
                write_point_cloud(folder / f"pcd{image_id}.txt", frame.depth_m, inputs.window.calibration.intrinsics)
            images.append(
                {
                    "image_id": image_id,
                    "placement": asdict(placement),
                    "positives": len(positives),
                    "negatives": len(negatives),
                    "extent_px": _extent_px(clean.depth_m, table_m, crop_origin, inputs.crop),
                    "realism": {key: value for key, value in to_plain(realism).items() if key not in ("type", "truth")},
                }
            )
    finally:
        renderer.close()
    return {
        "object_id": task.object_id,
        "family": task.family,
        "kind": obj.kind,
        "category": obj.spec.category,
        "draws": draws,
        "nearest_held_out": {"name": nearest[0], "distance_m": round(nearest[1], 4)},
        "table_rgba": table_rgba,
        "spec": {key: value for key, value in to_plain(obj.spec).items() if key != "placements"},
        "images": images,
    }


def image_rects(
    grasps: ObjectGrasps, depth_m: np.ndarray, base_T_object: np.ndarray, camera_T_base: np.ndarray, window: Window
) -> tuple[list[GraspRect], list[GraspRect]]:
    """The rectangles of an image: inside it, and (positives) with their centre in view."""
    positives, negatives, _ = image_rects_with_kinds(grasps, depth_m, base_T_object, camera_T_base, window)
    return positives, negatives


def image_rects_with_kinds(
    grasps: ObjectGrasps, depth_m: np.ndarray, base_T_object: np.ndarray, camera_T_base: np.ndarray, window: Window
) -> tuple[list[GraspRect], list[GraspRect], list[FailureKind]]:
    """:func:`image_rects`, and why each kept negative fails (:attr:`~rtgrasp_robot.dataset.sim_grasps.Grasp.failure`,
    in the negatives' order)."""
    k = window.calibration.intrinsics
    out: tuple[list[GraspRect], list[GraspRect]] = ([], [])
    kinds: list[FailureKind] = []
    for kept, kind in zip(out, (grasps.positives, grasps.negatives)):
        for g in kind:
            rect = grasp_rect(g, base_T_object, camera_T_base, k)
            v = rect.vertices()
            if not np.all((v >= 0) & (v <= [k.width_px - 1, k.height_px - 1])):
                continue
            if kept is out[0]:
                u_px, v_px = int(round(rect.x)), int(round(rect.y))
                if abs(float(depth_m[v_px, u_px]) - centre_depth_m(g, base_T_object, camera_T_base)) > OCCLUDED_M:
                    continue
            else:
                kinds.append(g.failure or FailureKind.FAILED)
            kept.append(rect)
    return out[0], out[1], kinds


def check_output(out: Path, force: bool) -> None:
    """Refuse an output that is a file, or a non-empty folder (``--force``: one this verb wrote,
    which is then emptied of what it wrote).

    Raises:
        ConfigError: What is wrong with it and what to do.
    """
    prepare_tree_output(out, force, manifest_format=MANIFEST_FORMAT, verb="dataset sim")


def write_sim_dataset(
    out: Path,
    settings: SimSettings,
    inputs: SimInputs,
    *,
    force: bool = False,
    progress: bool = True,
    sources: dict[str, str] | None = None,
) -> dict[str, Any]:
    """Generate, render and write the tree.

    Args:
        out: The output folder (absent, empty, or with ``force`` a previous output).
        settings: Families, counts, seed, workers.
        inputs: The workcell.
        force: Replace a previous ``dataset sim`` output.
        progress: Show a progress bar.
        sources: Inputs to record in the manifest (name to path), hashed.

    Returns:
        The manifest (also written as ``manifest.json``).
    """
    from tqdm import tqdm

    tasks = plan_objects(settings)
    check_output(out, force)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(task, settings, str(out)) for task in tasks]
    objects: list[dict[str, Any]] = []
    bar = tqdm(total=len(tasks) * settings.images_per_object, unit="image", desc="rendering", disable=not progress)
    if settings.workers > 1:
        # spawned, not forked: a parent that has rendered holds an EGL context a fork cannot share
        with get_context("spawn").Pool(settings.workers, initializer=_start_worker, initargs=(inputs,)) as pool:
            for entry in pool.imap(render_object, jobs, chunksize=1):
                objects.append(entry)
                bar.update(len(entry["images"]))
    else:
        _start_worker(inputs)
        for job in jobs:
            objects.append(render_object(job))
            bar.update(settings.images_per_object)
    bar.close()
    write_object_map(
        out / "objects.csv",
        {image["image_id"]: ObjectEntry(entry["object_id"], entry["category"]) for entry in objects for image in entry["images"]},
        "# written by `rtgrasp-robot dataset sim`: every image's generated object and its category (see manifest.json)\n",
    )
    specs = json.dumps([entry["spec"] for entry in objects], sort_keys=True).encode()
    manifest = {
        "format": MANIFEST_FORMAT,
        "settings": asdict(settings),
        "sources": {
            name: {"path": path, "sha256": hashlib.sha256(Path(path).read_bytes()).hexdigest()} for name, path in (sources or {}).items()
        },
        "window": {"u0_px": inputs.window.u0_px, "v0_px": inputs.window.v0_px, "crop": asdict(inputs.crop)},
        "held_out_tolerance_m": HELD_OUT_TOLERANCE_M,
        "objects_sha256": hashlib.sha256(specs).hexdigest(),
        "images": sum(len(entry["images"]) for entry in objects),
        "objects": objects,
    }
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return manifest


def default_workers() -> int:
    """All cores."""
    return os.cpu_count() or 1
