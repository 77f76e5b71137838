"""Which of a run folder's ``checkpoint-*`` folders are complete, so ``train --resume`` never
starts from a half-written one (a Ctrl-C, a kill or a full disk during a save).

The trainer writes a checkpoint's files into ``checkpoint-N`` one after another. Once the last
one is written, :class:`MarkComplete` adds ``checkpoint-complete.json`` (itself written to a
temporary name and renamed): a checkpoint without it is incomplete, and a resume removes it and
continues from the last complete one.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path
from typing import Any

from rtgrasp_robot.config.outputs import write_text_atomic
from rtgrasp_robot.errors import ConfigError, ModelLoadError

COMPLETE_MARK = "checkpoint-complete.json"
TRAINER_STATE = "trainer_state.json"
_CHECKPOINT = re.compile(r"checkpoint-(\d+)")


def checkpoints(run_dir: Path) -> list[tuple[int, Path]]:
    """Every ``checkpoint-N`` folder of a run, by step."""
    found = [(int(m.group(1)), p) for p in Path(run_dir).glob("checkpoint-*") if p.is_dir() and (m := _CHECKPOINT.fullmatch(p.name))]
    return sorted(found)


def is_complete(checkpoint: Path) -> bool:
    """Whether a checkpoint was written to its end: it has its mark and a trainer state that parses."""
    if not (checkpoint / COMPLETE_MARK).is_file():
        return False
    try:
        state = json.loads((checkpoint / TRAINER_STATE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(state, dict) and "global_step" in state


def resume_checkpoint(run_dir: Path) -> Path:
    """The last complete checkpoint of a run, after removing the incomplete ones after it.

    Args:
        run_dir: The run folder (``train --out``).

    Returns:
        The checkpoint folder to resume from.

    Raises:
        ConfigError: The run folder holds no complete checkpoint.
    """
    found = checkpoints(run_dir)
    complete = [(step, path) for step, path in found if is_complete(path)]
    if not complete:
        what = f"only incomplete checkpoints ({', '.join(p.name for _, p in found)})" if found else "no checkpoint"
        raise ConfigError(
            str(run_dir),
            "--resume",
            f"the run folder holds {what}, so there is nothing to resume; start it again without --resume in a new --out",
        )
    last_step, last = complete[-1]
    for step, path in found:
        if step > last_step:
            print(f"removed the incomplete {path.name} (interrupted while it was saved); resuming from {last.name}")
            shutil.rmtree(path)
    return last


def mark_complete_callback() -> Any:
    """A ``TrainerCallback`` that marks each checkpoint complete once the trainer has saved it."""
    from transformers import TrainerCallback

    class MarkComplete(TrainerCallback):
        def on_save(self, args, state, control, **kwargs):
            if state.is_world_process_zero:
                folder = Path(args.output_dir) / f"checkpoint-{state.global_step}"
                if folder.is_dir():
                    write_text_atomic(folder / COMPLETE_MARK, json.dumps({"global_step": state.global_step}))

    return MarkComplete()


def load_whole_model(model: Any, checkpoint: Path) -> None:
    """Load a whole-model checkpoint's weights into ``model``, in place, every one of them.

    The trainer saves a whole model as ``save_pretrained`` does, under the checkpoint names
    transformers keeps for LLaVA (``language_model.model.*``), but its own resume loads that file
    into the model's names (``model.language_model.*``) without strictness, so nothing would load
    and the run would go on from the base's weights. This loads through ``from_pretrained``, which
    maps the names, and then copies every tensor.

    Args:
        model: The model being trained (not a PEFT model: its adapters resume on their own).
        checkpoint: The ``checkpoint-N`` folder.

    Raises:
        ModelLoadError: The checkpoint's weights are not the model's (a different architecture).
    """
    saved = type(model).from_pretrained(str(checkpoint), dtype=model.dtype, device_map="cpu")
    try:
        model.load_state_dict(saved.state_dict(), strict=True)
    except RuntimeError as error:
        first = str(error).strip().splitlines()[0]
        raise ModelLoadError(
            str(checkpoint), "--resume", f"the checkpoint's weights do not fit the model being trained ({first})"
        ) from None


def whole_model_resuming(trainer_class: type) -> type:
    """``trainer_class`` with a resume that loads a whole-model checkpoint by :func:`load_whole_model`."""
    from peft import PeftModel

    class WholeModelResuming(trainer_class):
        def _load_from_checkpoint(self, resume_from_checkpoint: str, model: Any = None) -> None:
            model = self.model if model is None else model
            if isinstance(model, PeftModel) or not (Path(resume_from_checkpoint) / "model.safetensors").is_file():
                super()._load_from_checkpoint(resume_from_checkpoint, model)
                return
            load_whole_model(model, Path(resume_from_checkpoint))

    WholeModelResuming.__name__ = trainer_class.__name__
    return WholeModelResuming
