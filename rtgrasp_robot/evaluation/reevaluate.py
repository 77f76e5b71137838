"""``rtgrasp-robot reevaluate``: another predictor on a session's logged crops, against what the arm did.

Each finished trial whose executed grasp gives a rectangle (:mod:`rtgrasp_robot.dataset.logged_trials`:
lifted, or failed on the object) is predicted again from its logged crop (colour, depth and the
crop's intrinsics) and instruction, with the camera pose it ran with. The new grasp is scored
with the rectangle metric of ``eval`` (:mod:`rtgrasp_robot.evaluation.metric`: IoU over 25% and
angle within 30 degrees, the prediction taking the rectangle's own w and h) against the executed
grasp's rectangle: matching a lifted grasp is good, matching a failed one is bad. A new grasp that
matches neither is not judged wrong: it may well be another good grasp, which only the robot can
tell. No robot and no simulator are used.

Outputs: ``reevaluation.csv`` (one row per object and an ``all objects`` row, each with the session
and the predictor, for ``report --reevaluation``), ``reevaluation.txt`` (the table) and
``predictions.jsonl`` (one line per trial).
"""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.dataset.logged_trials import GraspLabel, LoggedTrial, executed_rect, finished_records, grasp_label, load_trial
from rtgrasp_robot.errors import PredictionError, SessionError
from rtgrasp_robot.evaluation.metric import grasp_correct
from rtgrasp_robot.predictors.predictor import GraspPredictor, Observation
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.rgbd import CropView

ALL_OBJECTS = "all objects"
CSV_FILE, TABLE_FILE, PREDICTIONS_FILE = "reevaluation.csv", "reevaluation.txt", "predictions.jsonl"
CAMERA_TOLERANCE = 1e-6
"""How far two trials' logged ``base_T_camera`` may differ and still be one calibration (float32 in the log)."""
CSV_HEADER = ("session", "predictor", "object", "lifted", "lifted_matched", "failed", "failed_matched", "no_grasp")


@dataclass
class ObjectTally:
    """One object's (or all objects') counts.

    Attributes:
        lifted: Trials whose executed grasp lifted the object.
        lifted_matched: Of those, new grasps that match the executed one.
        failed: Trials whose executed grasp failed on the object.
        failed_matched: Of those, new grasps that match the executed one.
        no_grasp: Trials where the new predictor gave no grasp (counted as matching nothing).
    """

    lifted: int = 0
    lifted_matched: int = 0
    failed: int = 0
    failed_matched: int = 0
    no_grasp: int = 0

    def add(self, label: GraspLabel, matched: bool, no_grasp: bool) -> None:
        """Count one trial."""
        if label is GraspLabel.POSITIVE:
            self.lifted += 1
            self.lifted_matched += matched
        else:
            self.failed += 1
            self.failed_matched += matched
        self.no_grasp += no_grasp


@dataclass
class Reevaluation:
    """A predictor's grasps on one session's crops.

    Attributes:
        session: The session folder.
        predictor: The new predictor's label.
        objects: Counts per object, in the journal's order.
        rows: One predictions-file row per trial.
        unjudged: Finished trials with no executed grasp to compare with, by reason.
    """

    session: Path
    predictor: str
    objects: dict[str, ObjectTally] = field(default_factory=dict)
    rows: list[dict[str, Any]] = field(default_factory=list)
    unjudged: dict[str, int] = field(default_factory=dict)

    def overall(self) -> ObjectTally:
        """The counts over every object."""
        total = ObjectTally()
        for tally in self.objects.values():
            for name in CSV_HEADER[3:]:
                setattr(total, name, getattr(total, name) + getattr(tally, name))
        return total


def logged_camera(session: SessionDir) -> tuple[NDArray[np.float64], CropView, Path]:
    """The camera pose, a crop and the log file of the session's first trial to compare.

    Raises:
        SessionError: The session finished no trial, or none whose executed grasp can be judged.
        TrialLogError: That trial's log is missing or unreadable.
    """
    records = [r for r in finished_records(session) if grasp_label(r) is not GraspLabel.NONE]
    if not records:
        raise SessionError(
            f"'{session.path}' finished no trial whose executed grasp can be judged (none lifted, missed, slipped or was impossible); "
            "nothing to compare a predictor with"
        )
    trial = load_trial(session, records[0])
    return trial.base_T_camera, trial.crop, trial.session / records[0].rrd_name


def score_trial(predictor: GraspPredictor, trial: LoggedTrial) -> dict[str, Any]:
    """Predict a logged trial again and compare with its executed grasp; its predictions-file row.

    Raises:
        ValueError: The trial executed no grasp, or its crop has no depth at the grasp centre.
    """
    rect = executed_rect(trial)
    row: dict[str, Any] = {
        "trial": trial.trial_id,
        "object": trial.object_name,
        "label": trial.label.value,
        "reason": trial.record.reason,
        "executed": rect.as_list(),
    }
    try:
        p = predictor.predict(Observation(trial.crop, trial.instruction))
    except PredictionError as err:
        return row | {"matched": False, "error": err.code, "detail": err.reason}
    h, w = trial.crop.depth_m.shape
    matched = grasp_correct([p.x * w, p.y * h, p.theta_rad], [rect.as_list()])
    return row | {"matched": matched, "x": p.x, "y": p.y, "theta_rad": p.theta_rad, "text": p.text}


def reevaluate(
    session: SessionDir, predictor: GraspPredictor, label: str, *, on_trial: Callable[[str], object] | None = None
) -> Reevaluation:
    """Run ``predictor`` on every labelled trial of a session.

    Args:
        session: The session.
        predictor: The predictor to compare, built for the session's camera pose.
        label: How the predictor is named in the outputs.
        on_trial: Called with each trial's id once it is scored (a progress bar).

    Raises:
        SessionError: The session finished no trial, or its trials logged different camera poses.
        TrialLogError: A trial's log is missing or unreadable.
        ValueError: A trial's crop has no depth at its executed grasp.
    """
    result = Reevaluation(session.path, label)
    unjudged: dict[str, int] = {}
    camera: NDArray[np.float64] | None = None
    for record in finished_records(session):
        if grasp_label(record) is GraspLabel.NONE:
            unjudged[record.reason] = unjudged.get(record.reason, 0) + 1
            continue
        trial = load_trial(session, record)
        if camera is None:
            camera = trial.base_T_camera
        elif not np.allclose(trial.base_T_camera, camera, atol=CAMERA_TOLERANCE):
            raise SessionError(
                f"{session.path}: {trial.trial_id} logged another camera pose than the session's first trials; "
                "a session runs with one calibration, so its log was not written by one `run`"
            )
        row = score_trial(predictor, trial)
        result.rows.append(row)
        result.objects.setdefault(trial.object_name, ObjectTally()).add(trial.label, row["matched"], "error" in row)
        if on_trial is not None:
            on_trial(trial.trial_id)
    result.unjudged = unjudged
    return result


def _rate(matched: int, total: int) -> str:
    return "-" if not total else f"{100 * matched / total:.1f}% ({matched}/{total})"


def format_table(result: Reevaluation) -> str:
    """Per object and overall: how often the new grasp matches a lifted and a failed executed grasp."""
    header = ["Object", "matches lifted", "matches failed", "no grasp"]
    rows = [
        [name, _rate(t.lifted_matched, t.lifted), _rate(t.failed_matched, t.failed), str(t.no_grasp)] for name, t in result.objects.items()
    ]
    total = result.overall()
    rows.append([ALL_OBJECTS, _rate(total.lifted_matched, total.lifted), _rate(total.failed_matched, total.failed), str(total.no_grasp)])
    widths = [max(len(r[i]) for r in [header] + rows) for i in range(len(header))]
    lines = [f"{result.predictor} on the logged crops of {result.session}"]
    lines += ["  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))) for r in [header] + rows]
    lines.append("")
    lines.append(
        "A match is the rectangle metric of `eval` (IoU > 25%, angle < 30 degrees) against the executed grasp; "
        "matching a lifted grasp is good, a failed one bad; a grasp that matches neither may be another good one."
    )
    if result.unjudged:
        listed = ", ".join(f"{reason} {n}" for reason, n in sorted(result.unjudged.items(), key=lambda item: -item[1]))
        lines.append(f"Not compared: {sum(result.unjudged.values())} finished trials executed no grasp that can be judged ({listed}).")
    return "\n".join(lines)


def write_outputs(result: Reevaluation, out: Path) -> list[Path]:
    """Write the CSV, the table and the predictions into ``out`` (created); returns the files."""
    from rtgrasp_robot.config.outputs import atomic_file, write_text_atomic

    out.mkdir(parents=True, exist_ok=True)
    with atomic_file(out / CSV_FILE) as partial, open(partial, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(CSV_HEADER)
        for name, tally in [*result.objects.items(), (ALL_OBJECTS, result.overall())]:
            writer.writerow([str(result.session.resolve()), result.predictor, name, *(getattr(tally, k) for k in CSV_HEADER[3:])])
    write_text_atomic(out / TABLE_FILE, format_table(result) + "\n")
    write_text_atomic(out / PREDICTIONS_FILE, "".join(json.dumps(row) + "\n" for row in result.rows))
    return [out / CSV_FILE, out / TABLE_FILE, out / PREDICTIONS_FILE]
