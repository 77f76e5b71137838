"""Turning a training run into a self-contained model folder that ``run --model DIR`` loads."""

from __future__ import annotations

import shutil
from pathlib import Path

from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.llava.checksums import write_checksums

RUN_CARD = "run_card.json"
WHOLE_MODEL_FOLDERS = ("model", "merged")
"""Where a run keeps a whole model: ``model/`` (``--strategy full``) or ``merged/`` (``--merge``)."""


def export_run(run_dir: Path, out_dir: Path, *, force: bool = False) -> Path:
    """Copy a run's whole model, with its run card, to ``out_dir`` and write its checksums.

    Args:
        run_dir: A folder written by ``train``.
        out_dir: The model folder to write; it must not exist or be empty unless ``force``.
        force: Replace what is in ``out_dir``.

    Returns:
        ``out_dir``.

    Raises:
        ConfigError: Not a finished run, a run without a whole model, or an occupied output.
    """
    run_dir, out_dir = Path(run_dir), Path(out_dir)
    card = run_dir / RUN_CARD
    if not card.is_file():
        raise ConfigError(str(run_dir), "RUN_DIR", f"no {RUN_CARD}: not a finished `train` run")
    source = next((run_dir / name for name in WHOLE_MODEL_FOLDERS if (run_dir / name / "config.json").is_file()), None)
    if source is None:
        raise ConfigError(
            str(run_dir), "RUN_DIR", "the run holds no whole model (model/ or merged/); train with --strategy full, or LoRA with --merge"
        )
    if out_dir.exists() and not out_dir.is_dir():
        raise ConfigError(str(out_dir), "--out", "is a file; choose a folder")
    if out_dir.is_dir() and any(out_dir.iterdir()):
        if not force:
            raise ConfigError(str(out_dir), "--out", "is not empty; choose a new folder, or pass --force to replace it")
        shutil.rmtree(out_dir)
    shutil.copytree(source, out_dir, dirs_exist_ok=True)
    shutil.copy2(card, out_dir / RUN_CARD)
    write_checksums(out_dir)
    return out_dir
