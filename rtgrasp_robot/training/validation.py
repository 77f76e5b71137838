"""The ``Trainer`` callback that measures the validation curve as a run trains.

This module imports transformers when it loads: :func:`rtgrasp_robot.training.train.train` imports
it only once training starts.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from transformers import TrainerCallback

from rtgrasp_robot.training.curve import validation_accuracy, write_curve


@dataclass
class ValidationCurve:
    """What the validation of a run needs, and the points it measured.

    Attributes:
        model: The model being trained.
        processor: Its processor.
        entries: The held-out samples.
        data_dir: The dataset folder they are in.
        device: Where the model is (``cpu``, ``cuda``).
        dtype: The model's dtype.
        variant: The answer variant the predictor decodes.
        out: The run folder, which gets ``validation.csv`` and ``validation.png``.
        every: Measure every this many steps (0: only at the end).
        points: (step, accuracy) so far, a resumed run's included.
    """

    model: Any
    processor: Any
    entries: list[dict[str, Any]]
    data_dir: Path
    device: str
    dtype: Any
    variant: str
    out: Path
    every: int
    points: list[tuple[int, float]] = field(default_factory=list)

    def record(self, step: int) -> None:
        """Measure at ``step`` (replacing an earlier point there) and rewrite the files; only on rank 0."""
        if int(os.environ.get("RANK", "0")) != 0:
            return
        accuracy = validation_accuracy(self.model, self.processor, self.entries, self.data_dir, self.device, self.dtype, self.variant)
        self.points[:] = [p for p in self.points if p[0] != step] + [(step, accuracy)]
        write_curve(self.out, self.points)


class ValidateCallback(TrainerCallback):
    """Measures ``curve`` every ``curve.every`` steps and at the end of training.

    Args:
        curve: The run's validation.
    """

    def __init__(self, curve: ValidationCurve) -> None:
        self.curve = curve

    def on_step_end(self, args: Any, state: Any, control: Any, **kwargs: Any) -> None:
        """At every ``curve.every``-th step."""
        if self.curve.every and state.global_step % self.curve.every == 0:
            self.curve.record(state.global_step)

    def on_train_end(self, args: Any, state: Any, control: Any, **kwargs: Any) -> None:
        """At the end, unless the last step was measured already."""
        points = self.curve.points
        if not points or points[-1][0] != state.global_step:
            self.curve.record(state.global_step)
