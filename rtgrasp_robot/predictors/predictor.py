"""The predictor interface: a 400x400 crop and an instruction in, a grasp p = {x, y, theta} out."""

from __future__ import annotations

import abc
import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from rtgrasp_robot.config.loader import BackendConfig

if TYPE_CHECKING:
    from rtgrasp_robot.rgbd import CropView

_DEVICE = re.compile(r"auto|cpu|cuda(:\d+)?")
DEVICE_HELP = "use auto, cpu, cuda or cuda:N"
"""What a predictor's ``device`` setting takes, in words."""


def is_device_name(text: str) -> bool:
    """Whether ``text`` names a device a predictor can run on: ``auto``, ``cpu``, ``cuda`` or ``cuda:N``."""
    return bool(_DEVICE.fullmatch(text))


@dataclass(frozen=True, kw_only=True)
class PredictorConfig(BackendConfig):
    """Settings shared by every predictor backend."""

    kind = "predictor"


@dataclass(frozen=True)
class Observation:
    """What a predictor sees.

    Attributes:
        crop: The workcell's colour and depth crop with its intrinsics.
        instruction: The operator's instruction for this trial.
    """

    crop: CropView
    instruction: str


@dataclass(frozen=True)
class GraspPrediction:
    """A grasp in the crop, as RT-Grasp writes it.

    Attributes:
        x: Grasp centre column, normalised by the crop width (0 = left edge, 1 = right edge).
        y: Grasp centre row, normalised by the crop height (0 = top, 1 = bottom).
        theta_rad: Angle of the closing axis (the line between the finger pads) from the crop's
            +x axis, counter-clockwise as seen on screen, in [-pi/2, pi/2) [rad].
        text: The predictor's full answer (reasoning and pose).
        timings_s: Time spent per phase of the prediction [s], where the predictor measures it.
        width_px: The predicted opening width in crop pixels, where the predictor predicts one
            (RT-Grasp does not) [px].
    """

    x: float
    y: float
    theta_rad: float
    text: str = ""
    timings_s: dict[str, float] | None = None
    width_px: float | None = None

    def __post_init__(self) -> None:
        for name in ("x", "y"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                raise ValueError(f"{name} must be a normalised coordinate in [0, 1], got {value}")
        if not (math.isfinite(self.theta_rad) and -math.pi / 2 <= self.theta_rad < math.pi / 2):
            raise ValueError(f"theta_rad must lie in [-pi/2, pi/2), got {self.theta_rad}")


class GraspPredictor(abc.ABC):
    """Predicts one grasp per observation."""

    name: str = "predictor"

    @abc.abstractmethod
    def predict(self, observation: Observation) -> GraspPrediction:
        """Predict a grasp.

        Raises:
            NoGraspError: The predictor finds no grasp it can stand behind.
        """


@runtime_checkable
class RefinablePredictor(Protocol):
    """A predictor whose grasp can be refined in words: it keeps a conversation per observation.

    The conversation is the predictor's own; the caller only hands it back.
    """

    name: str

    def start(self, observation: Observation) -> tuple[Any, GraspPrediction]:
        """Begin a conversation about an observation; returns it and the first grasp."""

    def refine(self, conversation: Any, text: str) -> GraspPrediction:
        """Ask again with the history and ``text`` (e.g. "grasp the handle instead").

        Raises:
            PredictionError: The answer holds no usable grasp.
        """
