"""A session's finished trials as labelled grasps: the logged crop and the executed grasp's rectangle.

Everything comes from the session folder itself, never from the workcell's files (which may have
changed, or stayed on the robot's machine): the journal's record of each finished trial, and its
``.rrd``'s colour and depth crop (depth in whole mm, as logged), the crop's pinhole intrinsics,
``base_T_camera`` and the instruction the predictor was given.

The executed grasp is the journal's ``prediction`` (after any refinement: the grasp the arm went
to; of a trial of several attempts, ``run --attempts``, its last attempt's, with that attempt's
crop, the last one logged), at crop pixel ``u = x * w``, ``v = y * h`` and closing angle ``theta``. Its rectangle follows
``dataset sim``'s rule (:mod:`rtgrasp_robot.dataset.sim_grasps`): a lifted grasp is as wide as what
the fingers held after the lift (the journal's ``gripper_width_m``) plus
:data:`~rtgrasp_robot.dataset.sim_grasps.RECT_MARGIN_M` each side, at most the hand's opening; a
grasp that failed on the object (:data:`NEGATIVE_REASONS`) is the hand's whole opening; the jaw
size ``h`` is the pad's width. Both become pixels at the depth measured at the grasp centre
(the median within ``grasp.depth_window_px``, as ``run`` deprojects it).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.dataset.sim_grasps import OPENING_M, PAD_WIDTH_M, RECT_MARGIN_M
from rtgrasp_robot.errors import JournalContentError, NoDepthError, SessionError, TrialLogError
from rtgrasp_robot.geometry.calibration_file import Intrinsics
from rtgrasp_robot.geometry.deprojection import robust_depth_m
from rtgrasp_robot.geometry.rectangles import GraspRect
from rtgrasp_robot.record import entities as E
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.outcome import Reason
from rtgrasp_robot.record.trial_record import TrialRecord
from rtgrasp_robot.rgbd import CropView
from rtgrasp_robot.workcell.schema import GraspConfig

NEGATIVE_REASONS = (Reason.MISSED, Reason.SLIPPED, Reason.IMPOSSIBLE_GRASP, Reason.OPERATOR_REJECTED)
"""Failures judged on the object after the grasp was executed: the grasp itself was bad. The
others (no grasp, unreachable, a rejected plan, a collision with the table, a backend error) say
nothing about the rectangle, and give none."""
RGB_CHANNELS = 3
DEPTH_BYTES = 2


class GraspLabel(str, enum.Enum):
    """What a finished trial says about its executed grasp."""

    POSITIVE = "positive"
    """The object was lifted."""
    NEGATIVE = "negative"
    """The grasp was executed and failed on the object (:data:`NEGATIVE_REASONS`)."""
    NONE = "none"
    """No grasp was executed, or its failure says nothing about it."""


def grasp_label(record: TrialRecord) -> GraspLabel:
    """The label a journal record gives its executed grasp."""
    if record.prediction is None:
        return GraspLabel.NONE
    if record.succeeded:
        return GraspLabel.POSITIVE
    return GraspLabel.NEGATIVE if record.reason in NEGATIVE_REASONS else GraspLabel.NONE


@dataclass(frozen=True)
class LoggedTrial:
    """A finished trial with what its log holds.

    Attributes:
        session: The session's folder.
        record: The trial's journal record.
        crop: The logged colour and depth crop with its intrinsics (origin unknown: 0, 0).
        base_T_camera: The camera pose the trial ran with [m].
        instruction: The instruction the predictor was given.
    """

    session: Path
    record: TrialRecord
    crop: CropView
    base_T_camera: NDArray[np.float64]
    instruction: str

    @property
    def trial_id(self) -> str:
        """``<object>-<placement>``."""
        return self.record.trial

    @property
    def object_name(self) -> str:
        """The object's name in the object file."""
        return self.record.object_name

    @property
    def label(self) -> GraspLabel:
        """What the trial says about its executed grasp."""
        return grasp_label(self.record)


def executed_rect(trial: LoggedTrial, depth_window_px: int | None = None) -> GraspRect:
    """The executed grasp of a labelled trial as a rectangle in its crop [px].

    Args:
        trial: A trial whose label is positive or negative.
        depth_window_px: Radius of the depth median at the centre (default: ``grasp.depth_window_px``'s).

    Raises:
        ValueError: The trial executed no grasp, or its crop has no depth at the grasp centre.
    """
    p = trial.record.prediction
    if trial.label is GraspLabel.NONE or p is None:
        raise ValueError(f"{trial.trial_id} executed no grasp that gives a rectangle ({trial.record.reason})")
    h, w = trial.crop.depth_m.shape
    u_px, v_px, theta = p.x * w, p.y * h, p.theta_rad
    radius = GraspConfig().depth_window_px if depth_window_px is None else depth_window_px
    try:
        z_m = robust_depth_m(trial.crop.depth_m, u_px, v_px, radius)
    except NoDepthError as err:  # the logged crop disagrees with the journal
        raise ValueError(f"{trial.trial_id}: {err}") from None
    if trial.label is GraspLabel.POSITIVE:
        width_m = min((trial.record.gripper_width_m or 0.0) + 2 * RECT_MARGIN_M, OPENING_M)
    else:
        width_m = OPENING_M
    k = trial.crop.intrinsics
    c, s = math.cos(theta), math.sin(theta)
    along_px_per_m = math.hypot(k.fx_px * c, k.fy_px * s) / z_m
    across_px_per_m = math.hypot(k.fx_px * s, k.fy_px * c) / z_m
    return GraspRect(u_px, v_px, theta, width_m * along_px_per_m, PAD_WIDTH_M * across_px_per_m)


def _cell(readout: Any, entity: str, column: str, last: bool = False) -> Any:
    """The first value of a column as an Arrow scalar (images stay as buffers); with ``last``, the last."""
    batches = [b for b in readout.batches.get(entity, []) if column in b.schema.names and b.num_rows]
    if not batches:
        return None
    return batches[-1].column(column)[batches[-1].num_rows - 1] if last else batches[0].column(column)[0]


def _buffer(readout: Any, entity: str, column: str, last: bool = False) -> NDArray[np.uint8] | None:
    cell = _cell(readout, entity, column, last)
    if cell is None or not cell.is_valid:
        return None
    return np.asarray(cell.values.flatten().to_numpy(zero_copy_only=False), dtype=np.uint8)


def _crop(readout: Any, path: Path, last: bool = False) -> tuple[CropView, NDArray[np.float64]]:
    """The logged crop (with ``last``, the last one logged: a later attempt's) and ``base_T_camera``.

    Raises:
        TrialLogError: The log holds no crop, or one of another shape than its pinhole says.
    """
    pinhole = readout.first(E.CROP, "Pinhole:image_from_camera")
    resolution = readout.first(E.CROP, "Pinhole:resolution")
    rotation = readout.first(E.CAMERA, "Transform3D:mat3x3")
    translation = readout.first(E.CAMERA, "Transform3D:translation")
    rgb = _buffer(readout, E.CROP_RGB, "Image:buffer", last)
    depth = _buffer(readout, E.CROP_DEPTH, "DepthImage:buffer", last)
    if pinhole is None or resolution is None or rotation is None or translation is None or rgb is None or depth is None:
        raise TrialLogError(f"'{path}' holds no whole crop (colour, depth, pinhole and camera pose); was the trial captured?")
    w, h = (int(v) for v in resolution)
    if rgb.size != w * h * RGB_CHANNELS or depth.size != w * h * DEPTH_BYTES:
        raise TrialLogError(f"'{path}': the logged crop is not the {w}x{h} RGB and 16-bit depth that its pinhole and `run` describe")
    meter = float(readout.first(E.CROP_DEPTH, "DepthImage:meter") or 1000.0)
    depth_m = (depth.view("<u2").reshape(h, w).astype(np.float32) / meter).astype(np.float32)
    k = np.asarray(pinhole, dtype=float).reshape(3, 3).T  # Rerun stores matrices column-major
    intrinsics = Intrinsics(width_px=w, height_px=h, fx_px=float(k[0, 0]), fy_px=float(k[1, 1]), cx_px=float(k[0, 2]), cy_px=float(k[1, 2]))
    base_T_camera = np.eye(4)
    base_T_camera[:3, :3] = np.asarray(rotation, dtype=float).reshape(3, 3).T
    base_T_camera[:3, 3] = np.asarray(translation, dtype=float)
    return CropView(rgb.reshape(h, w, RGB_CHANNELS).copy(), depth_m, intrinsics, 0, 0), base_T_camera


def load_trial(session: SessionDir, record: TrialRecord) -> LoggedTrial:
    """Read a finished trial's log.

    Raises:
        TrialLogError: The ``.rrd`` is missing, unreadable, or holds no crop.
    """
    from rtgrasp_robot.record.reader import read_trial_log

    path = session.path / record.rrd_name
    readout = read_trial_log(path)
    crop, base_T_camera = _crop(readout, path, last=len(record.attempts or ()) > 1)
    instruction = readout.first(E.INFO, "instruction")
    return LoggedTrial(session.path, record, crop, base_T_camera, str(instruction or ""))


def finished_records(session: SessionDir) -> list[TrialRecord]:
    """The last finished record of each trial, in the order the journal first names them.

    Raises:
        SessionError: The session finished no trial.
        JournalContentError: A line is intact, but a value in it is not what ``run`` writes (a
            label made of it would be wrong), naming the trial and the key.
    """
    readout = session.journal.read()
    for skipped in readout.skipped:
        if skipped.content is not None:
            content = skipped.content
            raise JournalContentError(str(session.journal.path), content.trial or f"of line {skipped.number}", content.key, content.problem)
    finished = readout.finished()
    if not finished:
        raise SessionError(f"'{session.path}' holds no finished trial; run it first (rtgrasp-robot run --resume {session.path})")
    return list(finished.values())
