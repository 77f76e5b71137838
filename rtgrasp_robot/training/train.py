"""``rtgrasp-robot train``: pre-training or LoRA fine-tuning with the transformers ``Trainer``.

The run folder gets ``checkpoint-*`` folders (``--resume`` continues from the last one, with the
same data order), ``validation.csv`` and ``validation.png`` (rectangle-metric accuracy on a
held-out part of the training folds, whole images the run does not train on, at intervals), the trained weights (``adapter/`` for LoRA,
``projector.safetensors`` for pre-training, a whole ``model/`` for ``full``), optionally ``merged/`` (a full model),
``answer_variant.json`` (the answer variant trained on, also in ``adapter/``, ``model/`` and ``merged/``, so that the
predictor decodes that variant's answers), ``train_log.jsonl`` (every record the Trainer logs, one JSON
line a step; the console shows one progress bar instead), and ``run_card.json``.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from rtgrasp_robot.answer import write_variant_file
from rtgrasp_robot.config.builtin import package_file
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.geometry.windows import write_window_file
from rtgrasp_robot.training.curve import read_curve, validation_accuracy, write_curve
from rtgrasp_robot.training.data import Collator, GraspSamples, hold_out_images, repeat_categories, source_image, training_entries
from rtgrasp_robot.training.quantize import Quantization
from rtgrasp_robot.training.strategies import PAPER_DEFAULTS, PROJECTOR, apply_strategy

CONFIGS_DIR = package_file("rtgrasp_robot.training", "configs")
"""The shipped FSDP, DeepSpeed and accelerate configurations."""


@dataclass(frozen=True, kw_only=True)
class TrainSettings:
    """One training run; ``None`` means the paper's default for the strategy."""

    data: str
    variant: str = "rt"
    split: str = "image-wise"
    fold: int = 0
    base: str
    strategy: str = "lora"
    out: str
    learning_rate: float | None = None
    batch_size: int | None = None
    per_device_batch: int = 4
    epochs: float = 1.0
    max_steps: int = -1
    lora_r: int | None = None
    lora_alpha: int | None = None
    save_steps: int = 200
    validate_every: int = 200
    validation_samples: int = 64
    seed: int = 0
    pose_weight: float = 1.0
    category_weight: float = 1.0
    """Loss weight of a pose token relative to a reasoning token (:mod:`rtgrasp_robot.training.loss`)."""
    category_repeats: dict[str, int] | None = None
    """Times each training sample of a category appears (``--repeat-category``); others once."""
    report_to: str = "none"
    merge: bool = False
    fsdp: str | None = None
    deepspeed: str | None = None
    workers: int = 0
    """DataLoader worker processes; 0 loads the samples in the training process."""
    quantize: str = "none"
    """``none``, or ``4bit``: the frozen base held in 4-bit NF4 (QLoRA; CUDA with bitsandbytes only)."""

    def resolved(self) -> TrainSettings:
        """With the paper's defaults filled in."""
        defaults = PAPER_DEFAULTS[self.strategy]
        values = asdict(self)
        for key in ("learning_rate", "batch_size", "lora_r", "lora_alpha"):
            if values[key] is None and key in defaults:
                values[key] = defaults[key]
        return TrainSettings(**values)


def _write_answer_files(folder: Path, s: TrainSettings) -> None:
    """Record beside a trained model what its answers are and what it saw: the variant; for a
    variant with template reasoning the templates ``dataset build`` draws from, which the
    predictor can hold the reasoning to (``predictor.reasoning=templates``); and for data built
    with ``--object-window`` the window, which the predictor then cuts the same way."""
    import shutil

    from rtgrasp_robot.answer.templates import TEMPLATES_FILE, TEMPLATES_PATH
    from rtgrasp_robot.dataset.templates import TEMPLATE_VARIANTS

    write_variant_file(folder, s.variant)
    if s.variant in TEMPLATE_VARIANTS:
        shutil.copyfile(TEMPLATES_PATH, Path(folder) / TEMPLATES_FILE)
    if (side_px := dataset_window_px(Path(s.data))) > 0:
        write_window_file(folder, side_px)


def dataset_window_px(data_dir: Path) -> float:
    """The object window a dataset was built with (``dataset build --object-window``) [px]; 0 for none."""
    build = data_dir / "build.json"
    if not build.is_file():
        return 0.0
    return float(json.loads(build.read_text()).get("settings", {}).get("object_window_px", 0.0) or 0.0)


def _card_head(
    s: TrainSettings, data_dir: Path, base_info: dict[str, Any], train_entries: list[dict[str, Any]], validation: list[dict[str, Any]]
) -> dict[str, Any]:
    """The run card's fields that say what was trained on what."""
    return {
        "format": "rtgrasp-run/1",
        "settings": asdict(s),
        "base_model": str(Path(s.base).resolve()),
        "base_model_info": base_info,
        "dataset_sha256": json.loads((data_dir / "build.json").read_text()).get("sha256") if (data_dir / "build.json").exists() else None,
        "train_samples": len(train_entries),
        "validation_samples": len(validation),
        "validation_images": sorted(source_image(e) for e in validation),
    }


def _save_trained(out: Path, s: TrainSettings, model: Any, processor: Any) -> None:
    """Write the trained weights as the strategy keeps them, and the answer files beside them."""
    _write_answer_files(out, s)
    if s.strategy == "lora":
        model.save_pretrained(out / "adapter")
        _write_answer_files(out / "adapter", s)
    elif s.strategy == "full":
        model.save_pretrained(out / "model")
        processor.save_pretrained(out / "model")
        _write_answer_files(out / "model", s)
    else:
        from safetensors.torch import save_file

        projector = getattr(model.model, PROJECTOR)
        save_file({k: v.detach().cpu().contiguous() for k, v in projector.state_dict().items()}, str(out / "projector.safetensors"))
    if s.merge:
        merged = model.merge_and_unload() if s.strategy == "lora" else model
        merged.save_pretrained(out / "merged")
        processor.save_pretrained(out / "merged")
        _write_answer_files(out / "merged", s)


def _train_fsdp_on_cpus(
    s: TrainSettings, resume: bool, out: Path, data_dir: Path, train_entries: list[dict[str, Any]], validation: list[dict[str, Any]]
) -> dict[str, Any]:
    """``--fsdp`` where there is no GPU: :mod:`rtgrasp_robot.training.sharded_cpu`'s FSDP2 loop over gloo."""
    from rtgrasp_robot.llava.loading import load_vlm
    from rtgrasp_robot.llava.projector import describe_base
    from rtgrasp_robot.training.sharded_cpu import check_cpu_fsdp, train_sharded_cpu

    check_cpu_fsdp(s, resume)
    loaded: dict[str, Any] = {}

    def load() -> Any:
        loaded["vlm"] = load_vlm(Path(s.base), device="cpu", key="--base")
        return loaded["vlm"]

    def apply(model: Any) -> Any:
        return apply_strategy(model, s.strategy, lora_r=s.lora_r or 64, lora_alpha=s.lora_alpha or 32)

    def save(model: Any, processor: Any, steps: int) -> list[tuple[int, float]]:
        _save_trained(out, s, model, processor)
        vlm = loaded["vlm"]
        curve = [(steps, validation_accuracy(model, processor, validation, data_dir, "cpu", vlm.dtype, s.variant))]
        write_curve(out, curve)
        return curve

    trained = train_sharded_cpu(s, train_entries=train_entries, data_dir=data_dir, load=load, apply=apply, save=save)
    if not trained:
        return {}
    vlm = loaded["vlm"]
    card = _card_head(s, data_dir, describe_base(vlm.model, vlm.processor), train_entries, validation) | trained
    (out / "run_card.json").write_text(json.dumps(card, indent=2))
    return card


def train(settings: TrainSettings, *, resume: bool = False, callbacks: list[Any] | None = None, label: str = "train") -> dict[str, Any]:
    """Run training; returns the run card (also written to ``run_card.json``), or ``{}`` in the
    processes other than the main one of a distributed run.

    The console shows one progress bar (loss, learning rate, samples per second); the Trainer's
    records go to the run folder's ``train_log.jsonl``.

    Args:
        settings: The run.
        resume: Continue from the last checkpoint in the run folder.
        callbacks: Extra ``TrainerCallback`` objects.
        label: The progress bar's description.

    Raises:
        ConfigError: Missing dataset or base model, a run folder already in use without ``resume``,
            a missing ``--fsdp``/``--deepspeed`` config file, or DeepSpeed without a GPU.
        UsageError: A quantization that cannot take the strategy, the sharding or the merge.
    """
    import torch

    from rtgrasp_robot.training.validation import ValidateCallback, ValidationCurve

    s = settings.resolved()
    out = Path(s.out)
    checkpoint = _run_folder(out, resume)
    data_dir = Path(s.data)
    train_entries, validation = _samples(s, data_dir)
    quantization = Quantization.named(s.quantize)
    cuda = torch.cuda.is_available()
    _check_sharding(s, quantization, cuda=cuda)
    torch.manual_seed(s.seed)
    if s.fsdp and not cuda:
        return _train_fsdp_on_cpus(s, resume, out, data_dir, train_entries, validation)
    started = _Clock.start()
    vlm, model, base_info = _load_for_training(s, quantization)
    curve = ValidationCurve(
        model,
        vlm.processor,
        validation,
        data_dir,
        vlm.device,
        vlm.dtype,
        s.variant,
        out,
        s.validate_every,
        read_curve(out) if resume else [],
    )
    every = [ValidateCallback(curve), *_console_callbacks(out, label), *(callbacks or [])]
    trainer = _trainer(s, out, vlm.device, model, vlm.processor, train_entries, every)
    result = trainer.train(resume_from_checkpoint=str(checkpoint) if checkpoint else None)
    if not trainer.is_world_process_zero():
        return {}
    _save_trained(out, s, model, vlm.processor)
    card = _card_head(s, data_dir, base_info, train_entries, validation) | _card_tail(
        trainer, result, curve.points, vlm.device, started, checkpoint
    )
    (out / "run_card.json").write_text(json.dumps(card, indent=2))
    return card


def _run_folder(out: Path, resume: bool) -> Path | None:
    """Make the run folder; the checkpoint a resumed run continues from (``None``: a new run).

    Raises:
        ConfigError: The folder has checkpoints and ``resume`` is off, or ``resume`` finds no complete one.
    """
    from rtgrasp_robot.training.checkpoints import resume_checkpoint

    if out.exists() and any(out.glob("checkpoint-*")) and not resume:
        raise ConfigError(
            str(out), "--out", "this run folder already has checkpoints; pass --resume to continue it, or choose a new folder"
        )
    checkpoint = resume_checkpoint(out) if resume else None  # the last complete one; refuses a run with none
    out.mkdir(parents=True, exist_ok=True)
    return checkpoint


def _samples(s: TrainSettings, data_dir: Path) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The split's training samples, and the held-out whole images validated on.

    Raises:
        ConfigError: The split and fold have no samples, or ``category_repeats`` names a category they lack.
    """
    entries = training_entries(data_dir, s.variant, s.split, s.fold)
    if not entries:
        raise ConfigError(str(data_dir), "--data", "no training samples for this split and fold")
    images = len({source_image(e) for e in entries})
    train_entries, validation = hold_out_images(entries, min(s.validation_samples, max(1, images // 10)), s.seed)
    return repeat_categories(train_entries, s.category_repeats or {}), validation


def _check_sharding(s: TrainSettings, quantization: Quantization, *, cuda: bool) -> None:
    """``--fsdp`` and ``--deepspeed``, checked once, before anything loads: the config file is there,
    the quantization can be sharded, and DeepSpeed has GPUs (FSDP without one shards over gloo).

    Raises:
        ConfigError: A missing config file, or DeepSpeed without a GPU.
        UsageError: The quantization cannot take the strategy, the sharding or the merge.
    """
    for key, path in (("--fsdp", s.fsdp), ("--deepspeed", s.deepspeed)):
        if path and not Path(path).is_file():
            raise ConfigError(path, key, f"no such config file; the shipped ones are in {CONFIGS_DIR}")
    quantization.check(s.strategy, sharded=bool(s.fsdp or s.deepspeed), merge=s.merge)
    if s.deepspeed and not cuda:
        raise ConfigError(
            s.deepspeed, "--deepspeed", "DeepSpeed needs GPUs here; on CPU leave it out, or shard with --fsdp (gloo) under torchrun"
        )


def _load_for_training(s: TrainSettings, quantization: Quantization) -> tuple[Any, Any, dict[str, Any]]:
    """The base loaded as the quantization says, with the strategy applied, in training mode;
    returns the loaded VLM, the model to train and the base's description for the run card."""
    import torch

    from rtgrasp_robot.llava.projector import describe_base

    vlm = quantization.load(Path(s.base))
    base_info = describe_base(vlm.model, vlm.processor)
    torch.set_grad_enabled(True)
    model = quantization.prepare(vlm.model)
    model = apply_strategy(model, s.strategy, lora_r=s.lora_r or 64, lora_alpha=s.lora_alpha or 32)
    model.train()
    return vlm, model, base_info


def _training_arguments(s: TrainSettings, out: Path, device: str) -> Any:
    """The ``TrainingArguments`` of the run on ``device``: precision, sharding and accumulation follow from them."""
    import torch
    from transformers import TrainingArguments

    if s.batch_size is None or s.learning_rate is None:
        raise ValueError("the training arguments are made from resolved settings (TrainSettings.resolved)")
    cuda = device.startswith("cuda")
    bf16 = cuda and torch.cuda.is_bf16_supported()
    fsdp = bool(s.fsdp) or os.environ.get("ACCELERATE_USE_FSDP", "").lower() == "true"
    return TrainingArguments(
        output_dir=str(out),
        per_device_train_batch_size=s.per_device_batch,
        gradient_accumulation_steps=max(1, s.batch_size // (s.per_device_batch * _world_size())),
        learning_rate=s.learning_rate,
        num_train_epochs=s.epochs,
        max_steps=s.max_steps,
        lr_scheduler_type="cosine",
        warmup_steps=0.03,  # a fraction of the run, below 1
        logging_steps=1,
        save_steps=s.save_steps,
        save_total_limit=3,
        seed=s.seed,
        data_seed=s.seed,
        report_to=[] if s.report_to == "none" else [s.report_to],
        bf16=bf16,
        fp16=cuda and not bf16,
        # Under FSDP the shard units checkpoint themselves (the config's activation_checkpointing).
        activation_checkpointing=cuda and not fsdp,
        fsdp=True if s.fsdp else None,  # documented as a bool, annotated as a str
        fsdp_config=s.fsdp,
        deepspeed=s.deepspeed,
        remove_unused_columns=False,
        dataloader_num_workers=s.workers,
        use_cpu=not cuda,
        disable_tqdm=True,
    )


def _console_callbacks(out: Path, label: str) -> list[Any]:
    """The callbacks every run has: the console's progress bar (and ``train_log.jsonl``), and the
    mark that a checkpoint was written whole."""
    from rtgrasp_robot.training.checkpoints import mark_complete_callback
    from rtgrasp_robot.training.progress import LOG_NAME, TrainingConsole, console_callback

    return [console_callback(TrainingConsole(out / LOG_NAME, label=label)), mark_complete_callback()]


def _trainer(
    s: TrainSettings, out: Path, device: str, model: Any, processor: Any, train_entries: list[dict[str, Any]], callbacks: list[Any]
) -> Any:
    """The ``Trainer`` of the run (the weighted loss's where a loss weight is not 1), quiet but for the console's bar."""
    from transformers import Trainer

    from rtgrasp_robot.training.checkpoints import whole_model_resuming
    from rtgrasp_robot.training.loss import weighted_trainer_class
    from rtgrasp_robot.training.progress import quiet_trainer

    collator = Collator(processor, pose_weight=s.pose_weight, category_weight=s.category_weight)
    trainer_class: Any = whole_model_resuming(weighted_trainer_class() if collator.weighted else Trainer)
    trainer = trainer_class(
        model=model,
        args=_training_arguments(s, out, device),
        train_dataset=GraspSamples(train_entries, Path(s.data)),
        data_collator=collator,
        callbacks=callbacks,
    )
    quiet_trainer(trainer)
    return trainer


def _card_tail(
    trainer: Any, result: Any, curve: list[tuple[int, float]], device: str, started: _Clock, checkpoint: Path | None
) -> dict[str, Any]:
    """The run card's fields that say how the training went."""
    return {
        "steps": trainer.state.global_step,
        "final_train_loss": result.training_loss,
        "losses": [h["loss"] for h in trainer.state.log_history if "loss" in h],
        "validation": [{"step": k, "accuracy": a} for k, a in curve],
        "final_validation_accuracy": curve[-1][1] if curve else None,
        "device": device,
        "processes": _world_size(),
        # This process's own time: a resumed run counts from its resume; DDP's other ranks are not in it.
        "cpu_seconds": round(time.process_time() - started.cpu_s, 1),
        "wall_seconds": round(time.monotonic() - started.wall_s, 1),
        "resumed_from_step": int(checkpoint.name.rsplit("-", 1)[-1]) if checkpoint else None,
    }


@dataclass(frozen=True)
class _Clock:
    """When the training started: the monotonic clock and this process's CPU time [s]."""

    wall_s: float
    cpu_s: float

    @classmethod
    def start(cls) -> _Clock:
        return cls(time.monotonic(), time.process_time())


def _world_size() -> int:
    """The processes of a distributed run (1 without one)."""
    return int(os.environ.get("WORLD_SIZE", "1"))
