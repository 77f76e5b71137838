"""A per-object success chart for a session, as a PNG (drawn with OpenCV, no plotting library)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from rtgrasp_robot.record.trial_record import TrialRecord

BAR_RGB = (66, 133, 244)
GRID_RGB = (220, 220, 220)
TEXT_RGB = (40, 40, 40)


def plot_success(method: str, records: Iterable[TrialRecord], object_order: list[str], path: Path, placements: int = 5) -> Path:
    """Draw one bar per object: its successes out of its finished trials.

    Args:
        method: Predictor name, for the title.
        records: Journal records; finished ones count.
        object_order: Object names in file order; objects without a finished trial are left out.
        path: Where to write the PNG.
        placements: Trials per object (the scale of the bars).

    Returns:
        ``path``.

    Raises:
        OSError: The file cannot be written.
    """
    import cv2

    finished = {r.trial: r for r in records if r.finished}
    rows = []
    for name in object_order:
        done = [finished[f"{name}-{i}"] for i in range(1, placements + 1) if f"{name}-{i}" in finished]
        if done:
            rows.append((name, sum(r.succeeded for r in done), len(done)))
    bar_w, gap, left, top, plot_h, bottom = 26, 10, 60, 60, 260, 150
    width = max(480, left + len(rows) * (bar_w + gap) + 40)
    image = np.full((top + plot_h + bottom, width, 3), 255, np.uint8)
    font = cv2.FONT_HERSHEY_SIMPLEX
    total = sum(r[2] for r in rows)
    wins = sum(r[1] for r in rows)
    title = f"{method}: {100 * wins / total:.1f}% ({wins}/{total})" if total else f"{method}: no finished trials"
    cv2.putText(image, title, (left, 35), font, 0.7, TEXT_RGB, 2, cv2.LINE_AA)
    for k in range(placements + 1):
        y = top + plot_h - int(plot_h * k / placements)
        cv2.line(image, (left - 5, y), (width - 20, y), GRID_RGB, 1)
        cv2.putText(image, str(k), (left - 25, y + 5), font, 0.45, TEXT_RGB, 1, cv2.LINE_AA)
    for i, (name, won, finished_count) in enumerate(rows):
        x0 = left + gap + i * (bar_w + gap)
        h = int(plot_h * won / placements)
        if h:
            cv2.rectangle(image, (x0, top + plot_h - h), (x0 + bar_w, top + plot_h), BAR_RGB, -1)
        cv2.putText(image, f"{won}/{finished_count}", (x0, top + plot_h - h - 6), font, 0.35, TEXT_RGB, 1, cv2.LINE_AA)
        label = np.full((bar_w, bottom - 10, 3), 255, np.uint8)
        cv2.putText(label, name[:18], (4, bar_w - 8), font, 0.45, TEXT_RGB, 1, cv2.LINE_AA)
        rotated = cv2.rotate(label, cv2.ROTATE_90_CLOCKWISE)
        image[top + plot_h + 8 : top + plot_h + 8 + rotated.shape[0], x0 : x0 + bar_w] = rotated
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write {path}")
    return path
