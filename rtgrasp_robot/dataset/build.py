"""``rtgrasp-robot dataset build``: augmented samples, the answer variants, five folds per split.

Output folder::

    images/<image>_<k>.png                       400x400 augmented crops
    images/<image>_original.png                  the un-augmented centre 400x400 crop of each image
    depth/<image>_<k|original>.png               with --depth: the point cloud's depth, moved alike (16-bit)
    samples.jsonl                                one line per sample: its rectangles, target, the
                                                 answers of every variant (of those without a
                                                 reasoning template where its category is unfilled);
                                                 a refinement dialogue's first turn under ``refinement``,
                                                 a correction dialogue's under ``correction``
    originals.jsonl                              the same for the centre crops
    <variant>/<image-wise|object-wise>/fold<K>.json
                                                 the samples of fold K in LLaVA's conversation format,
                                                 each with every ground-truth rectangle kept alongside
    <variant>/<image-wise|object-wise>/fold<K>-original.json
                                                 the centre crops of fold K's images, alike
    build.json                                   settings, counts and the dataset's hash

Samples are deterministic for a seed: each one draws from its own generator, seeded by the build
seed, the image and the sample index, so the result does not depend on the number of workers.
"""

from __future__ import annotations

import contextlib
import enum
import hashlib
import json
import math
import os
import random
from dataclasses import asdict, dataclass, field
from multiprocessing import Pool
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from rtgrasp_robot.answer import Pose, instruction
from rtgrasp_robot.answer.feedback import FailureKind, feedback_text
from rtgrasp_robot.config.inputs import read_image
from rtgrasp_robot.config.outputs import atomic_folder
from rtgrasp_robot.dataset.augment import CROP_PX, AugmentSettings, affine, augment, transform_rects
from rtgrasp_robot.dataset.cornell import CornellImage, load_cornell, read_depth
from rtgrasp_robot.dataset.cornell_objects import UNKNOWN, ObjectEntry, read_object_map
from rtgrasp_robot.dataset.refinement import refinement_text
from rtgrasp_robot.dataset.splits import FOLDS, SPLITS, fold_of_images
from rtgrasp_robot.dataset.templates import ALL_VARIANTS, TEMPLATE_VARIANTS, VARIANTS, ReasoningTemplates, build_answer, load_templates
from rtgrasp_robot.errors import ConfigError, OutputWriteError
from rtgrasp_robot.geometry.rectangles import GraspRect
from rtgrasp_robot.geometry.windows import box_centre_extent, window_around

MAX_TRIES = 10
DEPTH_UNIT_M = 0.001
"""What one count of a ``depth/*.png`` stands for [m]: Cornell's point clouds are in millimetres."""
UNFILLED = ("", UNKNOWN)
"""Categories of an object map that nobody has filled in yet."""


@dataclass(frozen=True, kw_only=True)
class BuildSettings:
    """How the dataset is built."""

    samples_per_image: int = 86
    seed: int = 0
    depth: bool = False
    variants: tuple[str, ...] | None = None
    """The variants whose fold files are written; ``None``: the paper's :data:`VARIANTS`, less those
    that need categories where the map has unfilled ones (``samples.jsonl`` holds every variant's answer)."""
    workers: int = field(default_factory=lambda: os.cpu_count() or 1)
    augment: AugmentSettings = field(default_factory=AugmentSettings)
    refinement_fraction: float = 0.0
    """The share of augmented samples, of categories with a named part and with a negative rectangle
    in the crop, that become two-turn refinement dialogues (:mod:`~rtgrasp_robot.dataset.refinement`).
    They draw from a generator of their own, so at 0 the build is the one without them."""
    correction_fraction: float = 0.0
    """The share of augmented samples with a negative rectangle in the crop, and not drawn for a
    refinement, that become correction dialogues, as ``run --attempts`` holds them: a first answer
    that grasps a negative, the feedback the app gives after a failed grasp
    (:mod:`rtgrasp_robot.answer.feedback`), and the right answer. The feedback names why the
    negative fails where the tree says (``dataset sim``'s ``pcdXXXXcneg_kinds.txt``,
    :mod:`~rtgrasp_robot.dataset.negative_kinds`: off the object, too wide, the hand on the object,
    the wrong part); Cornell's rectangles do not, and get "The grasp failed. Grasp it again.".
    Drawn from a generator of their own, as refinements are."""
    object_window_px: float = 0.0
    """Where positive, each crop is the object's window (:mod:`rtgrasp_robot.geometry.windows`) of at
    least this many crop pixels, resampled to 400x400, as the predictor of a model trained on it
    cuts it; 0: the whole crop."""
    window_jitter: float = 0.15
    """An augmented sample's window centre moves by up to this share of ``object_window_px`` each
    way, since the predictor centres it on the segmented object and the build on the rectangles."""


def _sample_seed(seed: int, image_id: str, k: int) -> int:
    return int.from_bytes(hashlib.sha256(f"{seed}/{image_id}/{k}".encode()).digest()[:8], "little")


class SampleSet(str, enum.Enum):
    """Which crops of the source images a fold file holds."""

    AUGMENTED = "augmented"
    """Rotated, zoomed and randomly cropped samples, ``--samples-per-image`` per image."""
    ORIGINAL = "original"
    """One un-augmented centre crop per image (the usual Cornell protocol)."""


def centre_crop_map(source_size: tuple[int, int]) -> np.ndarray:
    """The 2x3 map of the un-augmented centre 400x400 crop of a ``(width, height)`` image."""
    return affine(0.0, 1.0, (0.0, 0.0), source_size)


_Task = tuple[CornellImage, ObjectEntry, ReasoningTemplates, BuildSettings, str]


def _windowed(m: np.ndarray, image: CornellImage, settings: BuildSettings, rng: random.Random | None) -> np.ndarray:
    """``m`` (source to crop pixels) followed by the object window's map to a 400 px image, moved
    at random by ``rng`` (none for an original).

    The window is centred on the object's box where the tree has one (``dataset sim`` writes it
    from the rendered depth, as the predictor segments the object in depth), else on the box of
    the rectangles, positive and negative, that ``m`` keeps in the crop: both kinds, since the
    positives alone may lie on one part (a mug's handle). Without either it is ``m``.
    """
    if image.object_box_px is not None:
        u_min, v_min, u_max, v_max = image.object_box_px
        corners = np.array([[u_min, v_min], [u_max, v_min], [u_min, v_max], [u_max, v_max]])
        points = corners @ m[:, :2].T + m[:, 2]
    else:
        kept = transform_rects([*image.positives, *image.negatives], m)
        if not kept:
            return m
        points = np.concatenate([r.vertices() for r in kept])
    (u_px, v_px), extent_px = box_centre_extent(points)
    if rng is not None:
        reach = settings.window_jitter * settings.object_window_px
        u_px, v_px = u_px + rng.uniform(-reach, reach), v_px + rng.uniform(-reach, reach)
    window = window_around((u_px, v_px), extent_px, (CROP_PX, CROP_PX), settings.object_window_px)
    return window.window_from_crop(CROP_PX) @ np.vstack([m, [0.0, 0.0, 1.0]])


def _answers(entry: ObjectEntry, templates: ReasoningTemplates, pose: Pose, rng: random.Random) -> dict[str, str]:
    """Every variant's answer with ``pose`` (only those without a template where the category has none)."""
    if entry.category in templates.by_category:
        template = templates.draw(entry.category, rng)
        return {variant: build_answer(variant, pose, template) for variant in ALL_VARIANTS}
    return {variant: build_answer(variant, pose, "") for variant in ALL_VARIANTS if variant not in TEMPLATE_VARIANTS}


def _drawn(settings: BuildSettings, sample_id: str, kind: str, fraction: float, negatives: list) -> random.Random | None:
    """The sample's own generator for a ``kind`` of dialogue when the draw makes it one, else ``None``."""
    if fraction <= 0.0 or not negatives:
        return None
    rng = random.Random(_sample_seed(settings.seed, f"{sample_id}/{kind}", 0))
    return rng if rng.random() < fraction else None


def _wrong_turn(
    entry: ObjectEntry, templates: ReasoningTemplates, negatives: list, rng: random.Random
) -> tuple[FailureKind, dict[str, Any]]:
    """A negative drawn for a dialogue's first answer: its failure kind, and the turn's target and answers."""
    wrong, kind = rng.choice(negatives)
    pose = Pose(wrong.x / CROP_PX, wrong.y / CROP_PX, wrong.theta_rad)
    return kind, {"target": wrong.as_list(), "answers": _answers(entry, templates, pose, rng)}


def _refinement(task: _Task, sample_id: str, negatives: list) -> dict[str, Any] | None:
    """A refinement dialogue's first turn for a sample, or ``None`` (drawn per sample, on its own generator)."""
    _image, entry, templates, settings, _out = task
    rng = _drawn(settings, sample_id, "refinement", settings.refinement_fraction, negatives)
    text = refinement_text(entry.category, rng) if rng is not None else None
    if text is None or rng is None:
        return None
    _kind, turn = _wrong_turn(entry, templates, negatives, rng)
    return {"instruction": text, **turn}


def _correction(task: _Task, sample_id: str, negatives: list) -> dict[str, Any] | None:
    """A correction dialogue's first turn for a sample, or ``None`` (drawn per sample, on its own generator)."""
    _image, entry, templates, settings, _out = task
    rng = _drawn(settings, sample_id, "correction", settings.correction_fraction, negatives)
    if rng is None:
        return None
    kind, turn = _wrong_turn(entry, templates, negatives, rng)
    return {"instruction": feedback_text(kind), "failure_kind": kind.value, **turn}


def _negatives_in(image: CornellImage, m: np.ndarray) -> list[tuple[GraspRect, FailureKind]]:
    """The image's negatives moved by ``m`` that stay in the crop, each with why it fails
    (:attr:`FailureKind.FAILED` where the tree does not say)."""
    kinds = image.negative_kinds or (FailureKind.FAILED,) * len(image.negatives)
    return [(moved, kind) for rect, kind in zip(image.negatives, kinds) for moved in transform_rects([rect], m)]


def _write_png(path: Path, image: np.ndarray) -> None:
    """Write a PNG: encoded here and written by Python, so a full disk is an ``OSError`` (``cv2.imwrite``
    only returns ``False``)."""
    encoded, data = cv2.imencode(".png", image)
    if not encoded:
        raise OutputWriteError(str(path), "OpenCV could not encode the image")
    path.write_bytes(data.tobytes())


def _write_sample(
    task: _Task,
    sample_id: str,
    crop: np.ndarray,
    m: np.ndarray,
    rects: list,
    depth: np.ndarray | None,
    rng: random.Random,
    negatives: list | None = None,
) -> dict[str, Any]:
    """Write one sample's crop (and depth) and return its record; ``negatives`` (in the crop) may
    make it a refinement or a correction dialogue."""
    image, entry, templates, _settings, out = task
    name = f"images/{sample_id}.png"
    _write_png(Path(out) / name, crop)
    if depth is not None:
        moved = cv2.warpAffine(depth, m, (CROP_PX, CROP_PX), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        _write_png(Path(out) / f"depth/{sample_id}.png", np.clip(np.round(moved), 0, 65535).astype(np.uint16))
    target = rng.choice(rects)
    pose = Pose(target.x / CROP_PX, target.y / CROP_PX, target.theta_rad)
    text = instruction(rng)
    record = {
        "id": sample_id,
        "image": name,
        "source_image": image.image_id,
        "object": entry.object_id,
        "category": entry.category,
        "instruction": text,
        "target": target.as_list(),
        "rectangles": [r.as_list() for r in rects],
        "answers": _answers(entry, templates, pose, rng),
    }
    refinement = _refinement(task, sample_id, negatives or [])
    if refinement is not None:
        return record | {"refinement": refinement}
    correction = _correction(task, sample_id, negatives or [])
    return record if correction is None else record | {"correction": correction}


def _build_image(task: _Task) -> tuple[list[dict[str, Any]], dict[str, Any] | None]:
    """The augmented samples of one image, and its un-augmented centre crop (``None`` where no
    rectangle lies inside it)."""
    image, _entry, _templates, settings, _out = task
    source = read_image(image.rgb_path, cv2.IMREAD_COLOR, "Cornell image")
    depth = None
    if settings.depth:
        if image.pcd_path is None:
            raise ConfigError(str(image.rgb_path.parent), "", f"--depth needs pcd{image.image_id}.txt next to the image")
        depth = np.nan_to_num(read_depth(image.pcd_path), nan=0.0)
    records = []
    for k in range(settings.samples_per_image):
        rng = random.Random(_sample_seed(settings.seed, image.image_id, k))
        for _ in range(MAX_TRIES):
            crop, rects, m = augment(source, list(image.positives), rng, settings.augment)
            if rects and settings.object_window_px > 0:
                m = _windowed(m, image, settings, rng)
                crop = cv2.warpAffine(source, m, (CROP_PX, CROP_PX), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
                rects = transform_rects(list(image.positives), m)
            if rects:
                break
        else:
            continue
        dialogues = settings.refinement_fraction > 0.0 or settings.correction_fraction > 0.0
        negatives = _negatives_in(image, m) if dialogues else []
        records.append(_write_sample(task, f"{image.image_id}_{k:03d}", crop, m, rects, depth, rng, negatives))
    m = centre_crop_map((source.shape[1], source.shape[0]))
    if settings.object_window_px > 0:
        m = _windowed(m, image, settings, None)
    rects = transform_rects(list(image.positives), m)
    original = None
    if rects:
        crop = cv2.warpAffine(source, m, (CROP_PX, CROP_PX), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        rng = random.Random(_sample_seed(settings.seed, image.image_id, -1))
        original = _write_sample(task, f"{image.image_id}_{SampleSet.ORIGINAL.value}", crop, m, rects, depth, rng)
    return records, original


def llava_entry(record: dict[str, Any], variant: str) -> dict[str, Any]:
    """A sample in LLaVA's conversation format, with its (positive) rectangles kept alongside.

    A refinement or a correction dialogue has four turns: the instruction, the wrong answer, the
    refinement (or the feedback on the failed grasp) and the right answer; the rectangles are the
    last answer's.
    """
    turns = [{"from": "human", "value": "<image>\n" + record["instruction"]}]
    earlier = record.get("refinement") or record.get("correction")
    if earlier is not None:
        turns += [{"from": "gpt", "value": earlier["answers"][variant]}, {"from": "human", "value": earlier["instruction"]}]
    return {
        "id": record["id"],
        "image": record["image"],
        "conversations": turns + [{"from": "gpt", "value": record["answers"][variant]}],
        "rectangles": record["rectangles"],
        "source_image": record["source_image"],
        "object": record["object"],
        "category": record["category"],
    }


def choose_variants(
    requested: tuple[str, ...] | None, categories: list[tuple[str, str]], templates: ReasoningTemplates, object_map: str
) -> tuple[tuple[str, ...], dict[str, str]]:
    """The variants a map can give: those that need categories are skipped where some are unfilled.

    Args:
        requested: The variants asked for, or ``None`` for the paper's, less those the map cannot give.
        categories: Each image's id and category.
        templates: The reasoning templates.
        object_map: The map's path, for error messages.

    Returns:
        The variants to build, and each skipped one with the reason.

    Raises:
        ConfigError: A variant asked for by name needs categories the map leaves unfilled, or a
            variant that needs categories meets one without templates (a typing mistake).
    """
    wanted = requested or VARIANTS
    needing = [v for v in wanted if v in TEMPLATE_VARIANTS]
    if not needing:
        return tuple(wanted), {}
    unfilled = [image for image, category in categories if category in UNFILLED]
    misspelt = sorted({category for _, category in categories if category not in UNFILLED} - set(templates.by_category))
    if misspelt:
        raise ConfigError(
            object_map,
            "category",
            f"no reasoning templates for: {', '.join(misspelt)} (correct them, see reasoning_templates.yaml, "
            f"or build only --variants no-reasoning-a,no-reasoning-b)",
        )
    if not unfilled:
        return tuple(wanted), {}
    why = f"{len(unfilled)} of {len(categories)} images have no category ('{UNKNOWN}' or empty), e.g. {', '.join(unfilled[:3])}"
    if requested is not None:
        raise ConfigError(
            object_map,
            "category",
            f"--variants {','.join(needing)} needs every image's category: {why}; fill them in, or leave {','.join(needing)} out",
        )
    return tuple(v for v in wanted if v not in needing), {v: f"{why}; fill them in and build again to get it" for v in needing}


def build_dataset(cornell_dir: Path, out_dir: Path, object_map: Path, settings: BuildSettings, *, progress: bool = True) -> dict[str, Any]:
    """Build the dataset.

    Args:
        cornell_dir: The Cornell root (folders ``01``...).
        out_dir: Where to write (created; must be empty or absent).
        object_map: The reviewed image -> object -> category CSV.
        settings: Counts, seed and workers.
        progress: Show a progress bar.

    Returns:
        The build report (also written as ``build.json``).

    Raises:
        ConfigError: Missing inputs, unmapped images, categories without templates (or unfilled
            ones for a variant asked for by name that needs them), or a non-empty output folder.
        OutputWriteError: The dataset could not be written (a full disk); nothing is left in ``out_dir``.
    """
    images, report = load_cornell(cornell_dir)
    mapping = read_object_map(object_map)
    templates = load_templates()
    unknown_variants = [v for v in settings.variants or VARIANTS if v not in ALL_VARIANTS]
    if unknown_variants or settings.variants == ():
        raise ConfigError("<build>", "--variants", f"choose from {', '.join(ALL_VARIANTS)}, got {', '.join(unknown_variants) or 'none'}")
    missing = [i.image_id for i in images if i.image_id not in mapping]
    if missing:
        raise ConfigError(str(object_map), "", f"{len(missing)} images are not mapped, e.g. {', '.join(missing[:5])}")
    variants, skipped = choose_variants(
        settings.variants, [(i.image_id, mapping[i.image_id].category) for i in images], templates, str(object_map)
    )
    for variant, reason in skipped.items():
        print(f"skipped the {variant} variant: {reason}")
    out = Path(out_dir)
    if out.exists() and any(out.iterdir()):
        raise ConfigError(str(out), "", "the output folder is not empty; choose a new one")
    with atomic_folder(out) as partial:  # a Ctrl-C, an error or a full disk leaves no half-built dataset
        summary = _write_dataset(
            images, report, mapping, templates, variants, skipped, settings, partial, cornell_dir, object_map, progress
        )
    return summary


def _write_dataset(
    images: list[CornellImage],
    report: Any,
    mapping: dict[str, ObjectEntry],
    templates: ReasoningTemplates,
    variants: tuple[str, ...],
    skipped: dict[str, str],
    settings: BuildSettings,
    out: Path,
    cornell_dir: Path,
    object_map: Path,
    progress: bool,
) -> dict[str, Any]:
    """Write the samples, folds and ``build.json`` of a checked build into ``out``; returns the report."""
    from tqdm import tqdm

    (out / "images").mkdir(parents=True, exist_ok=True)
    if settings.depth:
        (out / "depth").mkdir(exist_ok=True)
    print(report.summary(len({mapping[i.image_id].object_id for i in images})))

    tasks = [(image, mapping[image.image_id], templates, settings, str(out)) for image in images]
    records: list[dict[str, Any]] = []
    originals: list[dict[str, Any]] = []
    bar = tqdm(total=len(tasks), unit="image", desc="building", disable=not progress)
    with Pool(settings.workers) if settings.workers > 1 else contextlib.nullcontext() as pool:
        for batch, original in pool.imap(_build_image, tasks, chunksize=1) if pool else map(_build_image, tasks):
            records.extend(batch)
            originals.extend([original] if original else [])
            bar.update(1)
    bar.close()

    digest = hashlib.sha256()
    for name, sample_set in (("samples.jsonl", records), ("originals.jsonl", originals)):
        with open(out / name, "w", encoding="utf-8") as handle:
            for record in sample_set:
                line = json.dumps(record, sort_keys=True)
                digest.update(line.encode())
                handle.write(line + "\n")
    folds = fold_of_images([i.image_id for i in images], {i.image_id: mapping[i.image_id].object_id for i in images}, settings.seed)
    for variant in variants:
        for split in SPLITS:
            folder = out / variant / split
            folder.mkdir(parents=True, exist_ok=True)
            for k in range(FOLDS):
                for which_set, chosen in ((SampleSet.AUGMENTED, records), (SampleSet.ORIGINAL, originals)):
                    entries = [llava_entry(r, variant) for r in chosen if folds[split][r["source_image"]] == k]
                    (folder / fold_file_name(k, which_set)).write_text(json.dumps(entries, indent=1))
    summary = {
        "format": "rtgrasp-dataset/1",
        "cornell_dir": str(Path(cornell_dir).resolve()),
        "object_map": str(Path(object_map).resolve()),
        "settings": {
            **asdict(settings),
            "augment": {**asdict(settings.augment), "max_rotation_deg": math.degrees(settings.augment.max_rotation_rad)},
        },
        "variants": list(variants),
        "skipped_variants": skipped,
        "images": len(images),
        "samples": len(records),
        "refinement_samples": sum("refinement" in r for r in records),
        "correction_samples": sum("correction" in r for r in records),
        "originals": len(originals),
        "originals_without_rectangles": len(images) - len(originals),
        "sha256": digest.hexdigest(),
        "folds": {split: {image: fold for image, fold in sorted(folds[split].items())} for split in SPLITS},
        "cornell": {"positives": report.positives, "negatives": report.negatives, "skipped_nan": report.skipped_nan},
    }
    (out / "build.json").write_text(json.dumps(summary, indent=2))
    return summary


def fold_file_name(fold: int, sample_set: SampleSet = SampleSet.AUGMENTED) -> str:
    """``fold<K>.json`` for the augmented samples, ``fold<K>-original.json`` for the originals."""
    return f"fold{fold}.json" if sample_set is SampleSet.AUGMENTED else f"fold{fold}-{sample_set.value}.json"


def load_fold(
    data_dir: Path, split: str, fold: int, variant: str = "rt", sample_set: SampleSet = SampleSet.AUGMENTED
) -> list[dict[str, Any]]:
    """The samples of one fold (the test set of fold ``fold``), augmented or original.

    Raises:
        ConfigError: The dataset folder or the fold file is missing.
    """
    path = Path(data_dir) / variant / split / fold_file_name(fold, sample_set)
    if not path.is_file() and sample_set is SampleSet.ORIGINAL and (Path(data_dir) / variant / split / fold_file_name(fold)).is_file():
        raise ConfigError(str(path), "", "this dataset has no original-image set (it was built before they were written); rebuild it")
    if not path.is_file() and (Path(data_dir) / "build.json").is_file() and not (Path(data_dir) / variant).is_dir():
        raise ConfigError(
            str(data_dir), "", f"the dataset has no {variant} variant; build it with `dataset build ... --variants` naming it"
        )
    if not path.is_file():
        raise ConfigError(str(path), "", "no such fold; build the dataset with `rtgrasp-robot dataset build` first")
    try:
        samples = json.loads(path.read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ConfigError(
            str(path), "", f"is not a readable fold ({err}); build the dataset again with `rtgrasp-robot dataset build`"
        ) from None
    if not isinstance(samples, list):
        raise ConfigError(
            str(path), "", "is not a fold (a JSON list of samples); build the dataset again with `rtgrasp-robot dataset build`"
        )
    for index, sample in enumerate(samples):
        problem = _sample_problem(sample)
        if problem:
            raise ConfigError(str(path), f"sample {index}", f"{problem}; it is not what `dataset build` writes: build the dataset again")
    return samples


def _sample_problem(sample: Any) -> str:
    """What makes a fold's entry unusable (``""``: nothing): the keys ``eval`` and ``train`` read."""
    if not isinstance(sample, dict):
        return f"is a JSON {type(sample).__name__}, not a sample"
    for key in ("id", "image"):
        if not isinstance(sample.get(key), str):
            return f"'{key}' is {sample.get(key)!r}, not text"
    turns = sample.get("conversations")
    if not (
        isinstance(turns, list)
        and turns
        and all(isinstance(t, dict) and isinstance(t.get("value"), str) and t.get("from") in ("human", "gpt") for t in turns)
    ):
        return "'conversations' is not a list of {from: human|gpt, value: text} turns"
    rects = sample.get("rectangles")
    if not (isinstance(rects, list) and rects and all(isinstance(r, list) and len(r) == 5 and all(_finite(v) for v in r) for r in rects)):
        return "'rectangles' is not a list of [x, y, theta, w, h] numbers"
    return ""


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def load_depth_m(data_dir: Path, sample_id: str) -> np.ndarray | None:
    """A sample's depth crop [m] (0 where there was no point), or ``None`` when the dataset was
    built without ``--depth``.

    Raises:
        ConfigError: The file is there but cannot be read.
    """
    path = Path(data_dir) / "depth" / f"{sample_id}.png"
    if not path.is_file():
        return None
    depth = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if depth is None or depth.ndim != 2:
        raise ConfigError(str(path), "", "not a 16-bit depth image; rebuild the dataset with --depth")
    return depth.astype(np.float32) * DEPTH_UNIT_M
