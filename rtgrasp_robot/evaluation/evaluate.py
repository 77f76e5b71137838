"""Running a predictor over a fold's test samples and scoring it with the rectangle metric.

A fold is scored on its original images (one un-augmented centre crop per Cornell image) and on
its augmented crops, and a model predictor under both decodings: constrained (the answer's
regex enforced) and unconstrained (free generation; an answer without a valid pose counts as
wrong, and the rate of those is reported).
"""

from __future__ import annotations

import json
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from rtgrasp_robot.dataset.augment import CROP_PX
from rtgrasp_robot.dataset.build import SampleSet, load_depth_m, load_fold
from rtgrasp_robot.errors import AnswerParseError, ConfigError, PredictionError
from rtgrasp_robot.evaluation.metric import grasp_correct
from rtgrasp_robot.geometry.calibration_file import Intrinsics
from rtgrasp_robot.predictors.predictor import GraspPredictor, Observation
from rtgrasp_robot.rgbd import CropView

DECODINGS = ("constrained", "unconstrained")
AS_CONFIGURED = "as configured"
"""The decoding of a predictor that offers no choice."""
PAPER_FIGURE = (SampleSet.AUGMENTED, "unconstrained")
"""The figure that matches the paper's Table I: it partitions its augmented samples into folds,
and LLaVA's generation is unconstrained."""

# The dataset has no camera; predictors that read only the image ignore these intrinsics.
NOMINAL_INTRINSICS = Intrinsics(width_px=CROP_PX, height_px=CROP_PX, fx_px=600.0, fy_px=600.0, cx_px=CROP_PX / 2, cy_px=CROP_PX / 2)


@dataclass(frozen=True)
class FoldResult:
    """Accuracy on one fold.

    Attributes:
        split: ``image-wise`` or ``object-wise``.
        fold: The fold.
        correct: Correct predictions.
        total: Samples evaluated.
        predictions_path: The predictions file.
        sample_set: The original images or the augmented crops.
        decoding: ``constrained``, ``unconstrained``, or ``as configured``.
        unparseable: Answers without a valid pose (counted as wrong).
    """

    split: str
    fold: int
    correct: int
    total: int
    predictions_path: Path
    sample_set: SampleSet = SampleSet.AUGMENTED
    decoding: str = AS_CONFIGURED
    unparseable: int = 0

    @property
    def accuracy(self) -> float:
        """Fraction correct."""
        return self.correct / self.total if self.total else 0.0


def decodings(predictor: GraspPredictor, names: tuple[str, ...] = DECODINGS) -> dict[str, GraspPredictor]:
    """The predictor under each of the decodings ``names``, for a predictor that offers them
    (``with_decoding(constrained=...)``, sharing its weights); otherwise itself, as configured."""
    with_decoding = getattr(predictor, "with_decoding", None)
    if with_decoding is None:
        return {AS_CONFIGURED: predictor}
    return {name: with_decoding(constrained=name == "constrained") for name in names}


def score_sample(predictor: GraspPredictor, sample: dict[str, Any], data_dir: Path) -> dict[str, Any]:
    """Predict one dataset sample and judge it; returns its predictions-file row (with the
    predicted opening width in crop pixels, ``width_px``, for a predictor that predicts one).

    Raises:
        ConfigError: The sample's image is missing, or the predictor reads depth and the dataset
            was built without it.
    """
    path = Path(data_dir) / sample["image"]
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ConfigError(str(path), "", "missing image; rebuild the dataset")
    rgb = np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8)  # 8-bit already: no copy
    depth_m = load_depth_m(data_dir, sample["id"])
    if depth_m is None:
        if getattr(predictor, "reads_depth_image", False):
            raise ConfigError(
                str(data_dir), "--data", f"the {predictor.name} predictor reads depth: build the dataset with `dataset build --depth`"
            )
        depth_m = np.zeros(rgb.shape[:2], np.float32)
    text = sample["conversations"][0]["value"].replace("<image>\n", "", 1)
    observation = Observation(CropView(rgb, depth_m, NOMINAL_INTRINSICS, 0, 0), text)
    row: dict[str, Any] = {"id": sample["id"]}
    try:
        p = predictor.predict(observation)
    except PredictionError as err:
        return row | {"correct": False, "error": err.code, "detail": err.reason}
    h, w = rgb.shape[:2]
    ok = grasp_correct([p.x * w, p.y * h, p.theta_rad], np.array(sample["rectangles"]))
    width = {} if p.width_px is None else {"width_px": p.width_px}
    return row | {"correct": ok, "x": p.x, "y": p.y, "theta_rad": p.theta_rad, "text": p.text} | width


def evaluate_fold(
    predictor: GraspPredictor,
    data_dir: Path,
    split: str,
    fold: int,
    predictions_path: Path,
    *,
    limit: int | None = None,
    progress: bool = True,
    variant: str = "rt",
    sample_set: SampleSet = SampleSet.AUGMENTED,
    decoding: str = AS_CONFIGURED,
) -> FoldResult:
    """Predict every test sample of a fold and score it; write one JSON line per prediction.

    Args:
        predictor: The predictor, decoding as ``decoding`` says (see :func:`decodings`).
        data_dir: The built dataset.
        split: ``image-wise`` or ``object-wise``.
        fold: The fold to test.
        predictions_path: The predictions file to write.
        limit: Only the first ``limit`` samples.
        progress: Show a progress bar.
        variant: Which variant's fold files to read (images, instructions and rectangles are
            the same in every variant).
        sample_set: The original images or the augmented crops.
        decoding: The name of the predictor's decoding, for the result.

    Raises:
        ConfigError: The fold is missing, or the predictor needs depth (the dataset has none).
    """
    from tqdm import tqdm

    from rtgrasp_robot.config.outputs import atomic_file

    if getattr(predictor, "needs_depth", False):
        raise ConfigError(
            "<eval>", "--predictor", f"the {predictor.name} predictor needs depth and a calibrated camera; evaluate a model predictor"
        )
    samples = load_fold(data_dir, split, fold, variant, sample_set)[:limit]
    predictions_path.parent.mkdir(parents=True, exist_ok=True)
    correct = unparseable = 0
    with atomic_file(predictions_path) as partial, open(partial, "w", encoding="utf-8") as out:
        for sample in tqdm(samples, unit="sample", desc=f"{split} fold {fold} {sample_set.value} {decoding}", disable=not progress):
            row = score_sample(predictor, sample, data_dir)
            correct += bool(row["correct"])
            unparseable += row.get("error") == AnswerParseError.code
            out.write(json.dumps(row) + "\n")
    return FoldResult(split, fold, correct, len(samples), predictions_path, sample_set, decoding, unparseable)


def evaluate_entries(predictor: GraspPredictor, entries: list[dict[str, Any]], data_dir: Path) -> tuple[int, int]:
    """Correct predictions and total over dataset entries (no file written)."""
    return sum(bool(score_sample(predictor, e, data_dir)["correct"]) for e in entries), len(entries)


def score_entries(predictor: GraspPredictor, entries: list[dict[str, Any]], data_dir: Path) -> dict[str, Any]:
    """``correct``, ``total``, ``unparseable`` and ``accuracy`` over dataset entries (no file written)."""
    rows = [score_sample(predictor, e, data_dir) for e in entries]
    correct = sum(bool(r["correct"]) for r in rows)
    unparseable = sum(r.get("error") == AnswerParseError.code for r in rows)
    return {"correct": correct, "total": len(rows), "unparseable": unparseable, "accuracy": correct / len(rows) if rows else 0.0}


def figure_name(sample_set: SampleSet, decoding: str) -> str:
    """How a figure is named in tables and files, e.g. ``original, unconstrained``."""
    return f"{sample_set.value}, {decoding}"


def table(method: str, results: list[FoldResult]) -> str:
    """Per-fold accuracies and mean +- std in the layout of the paper's Table I, one row per
    sample set and decoding, with the share of unparseable answers."""
    columns = [s for s in ("image-wise", "object-wise") if any(r.split == s for r in results)]
    rows = list(dict.fromkeys((r.sample_set, r.decoding) for r in results))
    name_width = max(len(f"{method} ({figure_name(*row)})") for row in rows) + 2
    header = f"{'Method':<{name_width}}" + "".join(
        f"{('Image-Wise (IW)' if c == 'image-wise' else 'Object-Wise (OW)'):>22}" for c in columns
    )
    lines = [header + f"{'unparseable':>14}"]
    for row in rows:
        chosen = [r for r in results if (r.sample_set, r.decoding) == row]
        cells = []
        for c in columns:
            values = [100 * r.accuracy for r in chosen if r.split == c]
            std = statistics.stdev(values) if len(values) > 1 else 0.0
            cells.append(
                "" if not values else f"{statistics.mean(values):>14.2f} ± {std:5.2f}" if len(values) > 1 else f"{values[0]:>22.2f}"
            )
        total = sum(r.total for r in chosen)
        rate = f"{100 * sum(r.unparseable for r in chosen) / total:.1f}%" if total else "n/a"
        lines.append(f"{f'{method} ({figure_name(*row)})':<{name_width}}" + "".join(f"{cell:>22}" for cell in cells) + f"{rate:>14}")
    lines.append("")
    lines += [
        f"  {r.split} fold {r.fold} {figure_name(r.sample_set, r.decoding)}: {100 * r.accuracy:.2f}% ({r.correct}/{r.total}"
        + (f", {r.unparseable} unparseable)" if r.unparseable else ")")
        for r in results
    ]
    return "\n".join(lines)
