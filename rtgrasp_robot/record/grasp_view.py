"""What a picture of one trial needs from its ``.rrd``: the crop, the drawn grasp and the outcome.

The grasp comes as :class:`~rtgrasp_robot.record.trial_log.TrialLog` drew it on the crop (the
line strips at :data:`~rtgrasp_robot.record.entities.CROP_GRASP`: two finger bars and the closing
axis, in crop pixels), so a picture shows what the viewer shows. After an operator's refinement
the last drawn grasp is the one the arm went to.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import TrialLogError
from rtgrasp_robot.record import entities as E

RGB_CHANNELS = 3
STRIPS_PER_GRASP = 3  # two finger bars and the closing axis
COLOR_MODEL_RGB = 2  # rerun's ColorModel.RGB
CHANNEL_DATATYPE_U8 = 6  # rerun's ChannelDatatype.U8


@dataclass(frozen=True)
class GraspJaws:
    """The predicted grasp as drawn on the crop [px].

    Attributes:
        jaw_a_px: The first finger bar, ``((u0, v0), (u1, v1))``.
        jaw_b_px: The second finger bar, in the same order, so the four points form a rectangle.
    """

    jaw_a_px: tuple[tuple[float, float], tuple[float, float]]
    jaw_b_px: tuple[tuple[float, float], tuple[float, float]]

    @property
    def centre_px(self) -> tuple[float, float]:
        """The grasp centre ``(u, v)`` [px]."""
        points = np.array([*self.jaw_a_px, *self.jaw_b_px])
        u, v = points.mean(axis=0)
        return float(u), float(v)

    @property
    def corners_px(self) -> list[tuple[float, float]]:
        """The rectangle's corners in drawing order [px]."""
        return [self.jaw_a_px[0], self.jaw_a_px[1], self.jaw_b_px[1], self.jaw_b_px[0]]


@dataclass(frozen=True)
class GraspView:
    """One trial as a picture shows it.

    Attributes:
        trial_id: ``<object>-<placement>`` (``None`` in a log that is not a trial log).
        object_name: The object.
        crop_rgb: The logged colour crop, ``(h, w, 3)`` uint8, or ``None`` when the trial ended
            before its capture.
        jaws: The last predicted grasp, or ``None`` when the predictor gave none.
        status: The trial's status (``None``: the log ends before the outcome).
        reason: Why it ended so.
        text: The predictor's text (its reasoning and pose), or ``""``.
    """

    trial_id: str | None
    object_name: str | None
    crop_rgb: NDArray[np.uint8] | None
    jaws: GraspJaws | None
    status: str | None
    reason: str | None
    text: str


def _last_cell(readout: Any, entity: str, column: str) -> Any:
    """The last valid Arrow cell of a column, or ``None``."""
    found = None
    for batch in readout.batches.get(entity, []):
        if column not in batch.schema.names:
            continue
        array = batch.column(column)
        for i in range(len(array)):
            if array[i].is_valid:
                found = array[i]
    return found


def crop_image(readout: Any) -> NDArray[np.uint8] | None:
    """The logged colour crop, or ``None`` where none was logged.

    Raises:
        TrialLogError: The logged image is not the 8-bit RGB crop that ``run`` logs.
    """
    buffer = _last_cell(readout, E.CROP_RGB, "Image:buffer")
    image_format = _last_cell(readout, E.CROP_RGB, "Image:format")
    if buffer is None or image_format is None:
        return None
    fmt = image_format.as_py()
    fmt = fmt[0] if isinstance(fmt, list) else fmt
    data = np.asarray(buffer.values.flatten().to_numpy(zero_copy_only=False), dtype=np.uint8)
    w, h = int(fmt["width"]), int(fmt["height"])
    if fmt.get("color_model") != COLOR_MODEL_RGB or fmt.get("channel_datatype") != CHANNEL_DATATYPE_U8 or data.size != w * h * RGB_CHANNELS:
        raise TrialLogError(f"'{readout.path}': the logged crop is not a {w}x{h} 8-bit RGB image as `run` logs it")
    return data.reshape(h, w, RGB_CHANNELS).copy()


def grasp_jaws(readout: Any) -> GraspJaws | None:
    """The last grasp drawn on the crop, or ``None`` where none was.

    Raises:
        TrialLogError: The drawing is not the two finger bars and closing axis that ``run`` draws.
    """
    cell = _last_cell(readout, E.CROP_GRASP, "LineStrips2D:strips")
    if cell is None:
        return None
    strips = cell.as_py()
    if len(strips) != STRIPS_PER_GRASP or any(len(s) != 2 for s in strips):
        raise TrialLogError(f"'{readout.path}': the grasp drawn on the crop is not two finger bars and a closing axis")
    (a0, a1), (b0, b1) = (((float(p[0]), float(p[1])) for p in strip) for strip in strips[:2])
    return GraspJaws((a0, a1), (b0, b1))


def grasp_view(readout: Any) -> GraspView:
    """What a picture of the trial shows, from its read log.

    Args:
        readout: A :class:`~rtgrasp_robot.record.reader.TrialReadout`.

    Raises:
        TrialLogError: The crop or the drawn grasp is not as ``run`` logs them.
    """
    return GraspView(
        trial_id=readout.first(E.INFO, "trial_id"),
        object_name=readout.first(E.INFO, "object"),
        crop_rgb=crop_image(readout),
        jaws=grasp_jaws(readout),
        status=readout.first(E.OUTCOME, "status"),
        reason=readout.first(E.OUTCOME, "reason"),
        text=str(readout.first(E.PREDICTOR_TEXT, "TextDocument:text") or ""),
    )
