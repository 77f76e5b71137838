"""``rtgrasp-robot train``: Reasoning Tuning of a LLaVA-family model on the built dataset, or
(``--arch grconvnet``) the GR-ConvNet baseline."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rtgrasp_robot.cli import train_grconvnet
from rtgrasp_robot.cli.numbers import COUNT, POSITIVE, SEED, Whole
from rtgrasp_robot.cli.options import threads_option
from rtgrasp_robot.dataset.splits import FOLDS, SPLITS
from rtgrasp_robot.dataset.templates import ALL_VARIANTS
from rtgrasp_robot.training.quantize import QUANTIZATIONS
from rtgrasp_robot.training.strategies import STRATEGIES
from rtgrasp_robot.training.train import CONFIGS_DIR


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``train`` verb."""
    parser = verbs.add_parser(
        "train",
        help="pre-train the projector or LoRA fine-tune on a fold of the dataset",
        description="Train on every fold but --fold (the paper's defaults: pretrain batch 32, lr 2e-3; lora r 64, alpha 32, batch 32, lr 5e-4).",
        parents=[threads_option()],
    )
    parser.add_argument(
        "--arch",
        choices=("llava", "grconvnet"),
        default="llava",
        help="llava: Reasoning Tuning of --base (default); grconvnet: the GR-ConvNet baseline, from scratch",
    )
    parser.add_argument("--data", type=Path, required=True, metavar="DIR", help="a folder written by `dataset build`")
    parser.add_argument(
        "--variant",
        choices=ALL_VARIANTS,
        default="rt",
        help="the answer variant to train on (rt-located: only if the dataset was built with it)",
    )
    parser.add_argument("--split", choices=SPLITS, default="image-wise", help=f"which folds: {' or '.join(SPLITS)} (default image-wise)")
    parser.add_argument("--fold", type=Whole(ge=0, le=FOLDS - 1), default=0, metavar="K", help="the held-out fold")
    parser.add_argument(
        "--base",
        type=Path,
        metavar="MODEL_DIR",
        help="the LLaVA model to tune, or a shipped model's id, e.g. rt-sim-tiny (required with --arch llava)",
    )
    parser.add_argument(
        "--strategy",
        choices=STRATEGIES,
        default="lora",
        help="pretrain or lora: the paper's; full: every weight trains, for small models trained from scratch",
    )
    parser.add_argument(
        "--out", type=Path, required=True, metavar="RUN_DIR", help="the run folder: checkpoints, the run card, the adapter or model"
    )
    parser.add_argument("--lr", type=POSITIVE, dest="learning_rate", help="learning rate (default: the paper's)")
    parser.add_argument("--batch-size", type=COUNT, help="effective batch (default 32), reached by gradient accumulation")
    parser.add_argument(
        "--per-device-batch",
        type=COUNT,
        default=4,
        metavar="N",
        help="samples per device per step (default 4); --batch-size is reached by accumulation",
    )
    parser.add_argument("--epochs", type=POSITIVE, default=1.0, help="passes over the training folds (default 1)")
    parser.add_argument("--max-steps", type=COUNT, default=-1, help="stop after N optimiser steps (default: --epochs decides)")
    parser.add_argument("--lora-r", type=COUNT, metavar="R", help="LoRA rank (default 64, the paper's)")
    parser.add_argument("--lora-alpha", type=COUNT, metavar="ALPHA", help="LoRA alpha (default 32, the paper's)")
    parser.add_argument("--save-steps", type=COUNT, default=200, metavar="N", help="steps between checkpoints (default 200)")
    parser.add_argument("--validate-every", type=Whole(ge=0), default=200, help="steps between validation-accuracy points")
    parser.add_argument(
        "--validation-samples",
        type=COUNT,
        default=64,
        metavar="N",
        help="held-out training images scored at each validation point (default 64)",
    )
    parser.add_argument(
        "--seed", type=SEED, default=0, help="seed of the data order, the held-out images and the initialisation (default 0)"
    )
    parser.add_argument(
        "--pose-weight",
        type=POSITIVE,
        default=1.0,
        metavar="W",
        help="loss weight of each pose token relative to a reasoning token, so the template text does not starve the pose (default 1)",
    )
    parser.add_argument(
        "--category-weight",
        type=POSITIVE,
        default=1.0,
        metavar="W",
        help="loss weight of each reasoning token that names the object's category (where the answer's template "
        "parts from other categories' templates), relative to other reasoning tokens (default 1)",
    )
    parser.add_argument(
        "--repeat-category",
        type=category_repeat,
        action="append",
        default=[],
        metavar="CATEGORY=N",
        help="show each training sample of CATEGORY N times per pass, e.g. mug=4 for a grasp on a small part; repeatable (default: each once)",
    )
    parser.add_argument("--report-to", choices=("none", "tensorboard", "wandb"), default="none", help="none, tensorboard or wandb")
    parser.add_argument("--merge", action="store_true", help="also export a merged full model to RUN_DIR/merged")
    parser.add_argument("--resume", action="store_true", help="continue from the last checkpoint in RUN_DIR")
    parser.add_argument(
        "--workers",
        type=Whole(ge=0),
        default=0,
        metavar="N",
        help="DataLoader worker processes that load and crop the samples (default 0: in the training process)",
    )
    parser.add_argument(
        "--quantize",
        choices=QUANTIZATIONS,
        default="none",
        help="4bit: QLoRA, the frozen base in 4-bit NF4 under LoRA (one CUDA GPU; pip install 'rtgrasp-robot[gpu]'); "
        "none: the base as saved (default)",
    )
    sharding = parser.add_mutually_exclusive_group()
    sharding.add_argument(
        "--fsdp",
        nargs="?",
        const=str(CONFIGS_DIR / "fsdp.json"),
        metavar="CONFIG.json",
        help="shard with FSDP2 under torchrun or accelerate launch (default config: the shipped fsdp.json); "
        "without a GPU, torchrun's processes shard over gloo (docs/training.md)",
    )
    sharding.add_argument(
        "--deepspeed",
        nargs="?",
        const=str(CONFIGS_DIR / "deepspeed_zero2.json"),
        metavar="CONFIG.json",
        help="use DeepSpeed (pip install deepspeed; default config: the shipped ZeRO-2 one; deepspeed_zero3.json is next to it)",
    )
    train_grconvnet.add_options(parser)
    parser.set_defaults(handler=handle)


def category_repeat(text: str) -> tuple[str, int]:
    """An argparse ``type``: ``CATEGORY=N``, N a whole number from 1 to 100."""
    category, sep, times = text.partition("=")
    if not sep or not category.strip():
        raise argparse.ArgumentTypeError(f"must be CATEGORY=N, e.g. mug=4, got {text[:40]!r}")
    try:
        return category.strip(), Whole(ge=1, le=100)(times)
    except argparse.ArgumentTypeError as error:
        raise argparse.ArgumentTypeError(f"{category.strip()}: {error}") from None


def handle(args: argparse.Namespace) -> int:
    """Run ``train``."""
    from rtgrasp_robot.config.outputs import check_output_folder
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.training.distributed import leave_process_group
    from rtgrasp_robot.training.train import TrainSettings, train

    if args.learning_rate is not None and not args.learning_rate > 0:
        raise UsageError(f"--lr must be a positive learning rate, got {args.learning_rate:g}")
    for option, value in (("--batch-size", args.batch_size), ("--per-device-batch", args.per_device_batch)):
        if value is not None and value < 1:
            raise UsageError(f"{option} must be at least 1, got {value}")
    for option, weight in (("--pose-weight", args.pose_weight), ("--category-weight", args.category_weight)):
        if not weight > 0:
            raise UsageError(f"{option} must be a positive weight, got {weight:g}")
    check_output_folder(args.out, force=None)  # an existing run folder is for --resume, which train checks
    train_grconvnet.check_options(args)
    if args.arch == "grconvnet":
        return train_grconvnet.handle(args)
    if args.base is None:
        raise UsageError("train needs --base MODEL_DIR, the LLaVA model to tune (or --arch grconvnet)")
    from rtgrasp_robot.config.shipped_models import resolve_model

    args.base = resolve_model(args.base, "--base") if not args.base.exists() else args.base

    fields = (
        "data",
        "variant",
        "split",
        "fold",
        "base",
        "strategy",
        "out",
        "learning_rate",
        "batch_size",
        "per_device_batch",
        "epochs",
        "max_steps",
        "lora_r",
        "lora_alpha",
        "save_steps",
        "validate_every",
        "validation_samples",
        "seed",
        "pose_weight",
        "category_weight",
        "report_to",
        "merge",
        "fsdp",
        "deepspeed",
        "workers",
        "quantize",
    )
    values: dict[str, Any] = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items() if k in fields}
    if args.repeat_category:
        values["category_repeats"] = dict(args.repeat_category)
    try:
        card = train(TrainSettings(**values), resume=args.resume)
    finally:
        leave_process_group()
    if not card:  # not the main process of a distributed run
        return 0
    accuracy = card["final_validation_accuracy"]
    print(
        f"trained {card['steps']} steps; final loss {card['final_train_loss']:.4f}; validation accuracy "
        f"{'n/a' if accuracy is None else f'{100 * accuracy:.1f}%'}; run card: {Path(args.out) / 'run_card.json'}"
    )
    if args.strategy == "full":  # a whole model: run it as it is, or export it with its card and checksums
        print(
            f"use it: rtgrasp-robot run --objects household.yaml --model {Path(args.out) / 'model'}"
            f"  (or: rtgrasp-robot model export {args.out} --out models/NAME)"
        )
    else:
        print(f"use it: rtgrasp-robot run --objects household.yaml --model {args.base} --adapter {args.out}")
    return 0
