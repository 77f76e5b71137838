"""Running a predictor over a fold's test samples and scoring it with the rectangle metric."""

from __future__ import annotations

import json
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from rtgrasp_robot.cameras.camera import CropView
from rtgrasp_robot.config.calibration import Intrinsics
from rtgrasp_robot.dataset.augment import CROP_PX
from rtgrasp_robot.dataset.build import load_depth_m, load_fold
from rtgrasp_robot.errors import ConfigError, PredictionError
from rtgrasp_robot.evaluation.metric import grasp_correct
from rtgrasp_robot.predictors.predictor import GraspPredictor, Observation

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
    """

    split: str
    fold: int
    correct: int
    total: int
    predictions_path: Path

    @property
    def accuracy(self) -> float:
        """Fraction correct."""
        return self.correct / self.total if self.total else 0.0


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
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    depth_m = load_depth_m(data_dir, sample["id"])
    if depth_m is None:
        if getattr(predictor, "reads_depth_image", False):
            raise ConfigError(str(data_dir), "--data", f"the {predictor.name} predictor reads depth: build the dataset with `dataset build --depth`")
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
    predictor: GraspPredictor, data_dir: Path, split: str, fold: int, predictions_path: Path, *, limit: int | None = None, progress: bool = True
) -> FoldResult:
    """Predict every test sample of a fold and score it; write one JSON line per prediction.

    Raises:
        ConfigError: The fold is missing, or the predictor needs depth (the dataset has none).
    """
    from tqdm import tqdm

    if getattr(predictor, "needs_depth", False):
        raise ConfigError("<eval>", "--predictor", f"the {predictor.name} predictor needs depth and a calibrated camera; evaluate a model predictor")
    samples = load_fold(data_dir, split, fold)[:limit]
    predictions_path.parent.mkdir(parents=True, exist_ok=True)
    correct = 0
    with open(predictions_path, "w", encoding="utf-8") as out:
        for sample in tqdm(samples, unit="sample", desc=f"{split} fold {fold}", disable=not progress):
            row = score_sample(predictor, sample, data_dir)
            correct += bool(row["correct"])
            out.write(json.dumps(row) + "\n")
    return FoldResult(split, fold, correct, len(samples), predictions_path)


def evaluate_entries(predictor: GraspPredictor, entries: list[dict[str, Any]], data_dir: Path) -> tuple[int, int]:
    """Correct predictions and total over dataset entries (no file written)."""
    return sum(bool(score_sample(predictor, e, data_dir)["correct"]) for e in entries), len(entries)


def table(method: str, results: list[FoldResult]) -> str:
    """Per-fold accuracies and mean +- std in the layout of the paper's Table I."""
    by_split: dict[str, list[float]] = {}
    for r in results:
        by_split.setdefault(r.split, []).append(100 * r.accuracy)
    columns = [s for s in ("image-wise", "object-wise") if s in by_split]
    header = f"{'Method':<20}" + "".join(f"{('Image-Wise (IW)' if c == 'image-wise' else 'Object-Wise (OW)'):>22}" for c in columns)
    cells = []
    for c in columns:
        values = by_split[c]
        std = statistics.stdev(values) if len(values) > 1 else 0.0
        cells.append(f"{statistics.mean(values):>14.2f} ± {std:5.2f}" if len(values) > 1 else f"{values[0]:>22.2f}")
    lines = [header, f"{method:<20}" + "".join(f"{cell:>22}" for cell in cells), ""]
    lines += [f"  {r.split} fold {r.fold}: {100 * r.accuracy:.2f}% ({r.correct}/{r.total})" for r in results]
    return "\n".join(lines)
