"""The console of a training run: one progress bar with the loss, the learning rate and the
samples per second, and every record the Trainer logs as one JSON line in the run folder.

The Trainer's own bar and its printed loss dictionaries are removed (:func:`quiet_trainer`). On a
terminal the bar redraws in place; when stderr is not a terminal (a log file, a pipe) it writes
one plain line every few steps instead, so the file does not fill with carriage returns.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path
from typing import IO, Any

LOG_NAME = "train_log.jsonl"
"""The run folder's log of the Trainer's records, one JSON object a line."""

LINES_PER_RUN = 20
"""Without a terminal, about this many progress lines per run (and always the last step)."""


class TrainingConsole:
    """Shows a run's progress and keeps its log; fed by :func:`console_callback`'s callback.

    The Trainer logs every step (``logging_steps=1``), after the step ends: :meth:`step` moves
    the bar, :meth:`record` logs the step and shows its loss and learning rate.

    Args:
        log_path: Where the records go (appended, so a resumed run continues its log).
        label: The bar's description.
        stream: Where the bar goes (default: stderr).
        interactive: Redraw a bar in place; ``None``: when ``stream`` is a terminal.
    """

    def __init__(self, log_path: Path, *, label: str = "train", stream: IO[str] | None = None, interactive: bool | None = None) -> None:
        self.log_path = Path(log_path)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.interactive = self.stream.isatty() if interactive is None else interactive
        self._bar: Any = None
        self._total_steps = 0
        self._every_steps = 1
        self._samples_per_step = 1
        self._first_step = 0
        self._start_s = 0.0
        self._last_line_step = -1
        self._latest: dict[str, float] = {}

    def begin(self, *, total_steps: int, start_step: int, samples_per_step: int) -> None:
        """Start the bar.

        Args:
            total_steps: Optimiser steps in the whole run.
            start_step: The step the run starts from (non-zero on a resume).
            samples_per_step: Samples in one optimiser step, over every process.
        """
        self._total_steps = total_steps
        self._every_steps = max(1, math.ceil(total_steps / LINES_PER_RUN))
        self._samples_per_step = samples_per_step
        self._first_step = start_step
        self._start_s = time.monotonic()
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        if self.interactive:
            from tqdm import tqdm

            self._bar = tqdm(
                total=total_steps, initial=start_step, unit="step", desc=self.label, file=self.stream, dynamic_ncols=True, leave=False
            )

    def record(self, step: int, logs: dict[str, Any]) -> None:
        """Append one Trainer record to the log and keep its loss and learning rate for the bar."""
        entry = {"step": step, **{k: v for k, v in logs.items() if k != "total_flos"}}
        with self.log_path.open("a") as handle:
            handle.write(json.dumps(entry) + "\n")
        for key in ("loss", "learning_rate"):
            if isinstance(logs.get(key), (int, float)):
                self._latest[key] = float(logs[key])
        if self._bar is not None:
            self._bar.set_postfix_str(self._figures(step), refresh=True)
        elif "loss" in logs and (step % self._every_steps == 0 or step >= self._total_steps):
            self._line(step)

    def step(self, step: int) -> None:
        """Advance the bar to optimiser step ``step``."""
        if self._bar is not None:
            self._bar.update(step - self._bar.n)

    def close(self, step: int) -> None:
        """Close the bar, leaving one line with the last figures."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        if step != self._last_line_step:
            self._line(step)

    def samples_per_second(self, step: int) -> float:
        """Samples trained per second of wall time since :meth:`begin`."""
        elapsed_s = time.monotonic() - self._start_s
        return (step - self._first_step) * self._samples_per_step / elapsed_s if elapsed_s > 0 else 0.0

    def _figures(self, step: int) -> str:
        parts = []
        if "loss" in self._latest:
            parts.append(f"loss {self._latest['loss']:.4f}")
        if "learning_rate" in self._latest:
            parts.append(f"lr {self._latest['learning_rate']:.2e}")
        parts.append(f"{self.samples_per_second(step):.1f} samples/s")
        return ", ".join(parts)

    def _line(self, step: int) -> None:
        self._last_line_step = step
        print(f"{self.label}: step {step}/{self._total_steps}, {self._figures(step)}", file=self.stream, flush=True)


def quiet_trainer(trainer: Any) -> None:
    """Remove the Trainer's own progress bar and log printer (whichever it installed)."""
    from transformers.trainer_callback import PrinterCallback, ProgressCallback

    for kind in (ProgressCallback, PrinterCallback):
        trainer.remove_callback(kind)


def console_callback(console: TrainingConsole) -> Any:
    """A ``TrainerCallback`` that feeds ``console`` from the main process only.

    Args:
        console: The console to feed.

    Returns:
        The callback, for ``Trainer(callbacks=...)``.
    """
    from transformers import TrainerCallback

    class Console(TrainerCallback):
        def on_train_begin(self, args, state, control, **kwargs):
            if state.is_world_process_zero:
                samples = args.train_batch_size * args.gradient_accumulation_steps * args.world_size
                console.begin(total_steps=state.max_steps, start_step=state.global_step, samples_per_step=samples)

        def on_log(self, args, state, control, logs=None, **kwargs):
            if state.is_world_process_zero and logs:
                console.record(state.global_step, logs)

        def on_step_end(self, args, state, control, **kwargs):
            if state.is_world_process_zero:
                console.step(state.global_step)

        def on_train_end(self, args, state, control, **kwargs):
            if state.is_world_process_zero:
                console.close(state.global_step)

    return Console()
