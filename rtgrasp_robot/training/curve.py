"""A training run's validation curve: rectangle-metric accuracy at steps, in ``validation.csv`` and ``validation.png``."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

CURVE_FILE = "validation.csv"
PLOT_FILE = "validation.png"


def plot_curve(rows: list[tuple[int, float]], path: Path) -> None:
    """Draw the (step, accuracy) points as a line on a 640 x 360 image at ``path``."""
    import cv2

    w, h, m = 640, 360, 50
    image = np.full((h, w, 3), 255, np.uint8)
    cv2.rectangle(image, (m, m // 2), (w - m // 2, h - m), (200, 200, 200), 1)
    cv2.putText(image, "validation accuracy (rectangle metric)", (m, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (40, 40, 40), 1, cv2.LINE_AA)
    if rows:
        steps = np.array([r[0] for r in rows], float)
        acc = np.array([r[1] for r in rows], float)
        span = max(steps.max() - steps.min(), 1.0)
        xs = m + (steps - steps.min()) / span * (w - 1.5 * m)
        ys = (h - m) - acc * (h - 1.5 * m)
        points = np.stack([xs, ys], 1).astype(np.int32)
        cv2.polylines(image, [points], False, (244, 133, 66), 2, cv2.LINE_AA)
        for x, y in points:
            cv2.circle(image, (int(x), int(y)), 3, (244, 133, 66), -1)
        cv2.putText(
            image,
            f"step {int(steps[-1])}: {100 * acc[-1]:.1f}%",
            (w - 220, 40),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.5,
            (40, 40, 40),
            1,
            cv2.LINE_AA,
        )
    for frac in (0.0, 0.5, 1.0):
        y = int((h - m) - frac * (h - 1.5 * m))
        cv2.putText(image, f"{int(frac * 100)}%", (8, y + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (40, 40, 40), 1, cv2.LINE_AA)
    cv2.imwrite(str(path), image)


def write_curve(out: Path, curve: list[tuple[int, float]]) -> None:
    """``validation.csv`` and ``validation.png`` of the run folder ``out``, from (step, accuracy) points."""
    with (out / CURVE_FILE).open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["step", "accuracy"])
        writer.writerows(curve)
    plot_curve(curve, out / PLOT_FILE)


def read_curve(out: Path) -> list[tuple[int, float]]:
    """The (step, accuracy) points a run folder's ``validation.csv`` holds; none without the file."""
    path = out / CURVE_FILE
    if not path.exists():
        return []
    with path.open(newline="") as handle:
        return [(int(r["step"]), float(r["accuracy"])) for r in csv.DictReader(handle)]


def validation_accuracy(
    model: Any, processor: Any, entries: list[dict[str, Any]], data_dir: Path, device: str, dtype: Any, variant: str
) -> float:
    """Rectangle-metric accuracy of the model, decoded as the predictor does for ``variant``, on ``entries``."""
    from rtgrasp_robot.evaluation.evaluate import evaluate_entries
    from rtgrasp_robot.llava.loading import LoadedVLM
    from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
    from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor

    was_training = model.training
    model.eval()
    vlm = LoadedVLM(processor=processor, model=model, device=device, dtype=dtype, path=Path("."), adapter=None)
    predictor = RtGraspPredictor(RtGraspPredictorConfig(model="<in memory>", max_reasoning_tokens=96, variant=variant), vlm=vlm)
    correct, total = evaluate_entries(predictor, entries, data_dir)
    if was_training:
        model.train()
    return correct / total if total else 0.0
