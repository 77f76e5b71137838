"""``rtgrasp-robot train --arch grconvnet``: its options and its handler."""

from __future__ import annotations

import argparse
from pathlib import Path

from rtgrasp_robot.cli.numbers import COUNT, Whole

LLAVA_ONLY = (
    "base",
    "variant",
    "strategy",
    "per_device_batch",
    "lora_r",
    "lora_alpha",
    "save_steps",
    "report_to",
    "merge",
    "resume",
    "fsdp",
    "deepspeed",
    "workers",
    "quantize",
)
"""``train`` options that tune a LLaVA model and mean nothing to GR-ConvNet."""
GRCONVNET_ONLY = ("input_px", "channels")


def add_options(parser: argparse.ArgumentParser) -> None:
    """Add the GR-ConvNet options to the ``train`` parser, and remember the LLaVA options' defaults."""
    group = parser.add_argument_group("--arch grconvnet")
    group.add_argument(
        "--input-px", type=Whole(ge=4), default=224, help="GR-ConvNet's input size, a multiple of 4 (default 224, the paper's)"
    )
    group.add_argument("--channels", type=COUNT, default=32, help="GR-ConvNet's base channels (default 32: about 1.9 M parameters)")
    parser.set_defaults(arch_defaults={name: parser.get_default(name) for name in LLAVA_ONLY + GRCONVNET_ONLY})


def check_options(args: argparse.Namespace) -> None:
    """Refuse options of the other architecture than ``--arch`` (given with a value other than their default).

    Raises:
        UsageError: Naming them.
    """
    from rtgrasp_robot.errors import UsageError

    others = LLAVA_ONLY if args.arch == "grconvnet" else GRCONVNET_ONLY
    given = [name for name in others if getattr(args, name) != args.arch_defaults[name]]
    if given:
        flags = "--" + ", --".join(n.replace("_", "-") for n in given)
        raise UsageError(
            f"{flags} {'do' if len(given) > 1 else 'does'} not apply to --arch {args.arch}; drop {'them' if len(given) > 1 else 'it'}"
        )


def handle(args: argparse.Namespace) -> int:
    """Train GR-ConvNet."""
    import sys

    from rtgrasp_robot.training.grconvnet import GrConvNetSettings, train_grconvnet

    optional = {k: getattr(args, k) for k in ("learning_rate", "batch_size") if getattr(args, k) is not None}
    settings = GrConvNetSettings(
        data=str(args.data),
        split=args.split,
        fold=args.fold,
        out=str(args.out),
        input_px=args.input_px,
        channels=args.channels,
        epochs=args.epochs,
        max_steps=args.max_steps,
        validate_every=args.validate_every,
        validation_samples=args.validation_samples,
        seed=args.seed,
        **optional,
    )
    card = train_grconvnet(settings, progress=sys.stderr.isatty())
    print(
        f"trained GR-ConvNet ({card['parameters']:,} parameters) {card['steps']} steps in {card['train_s']:.0f} s; final loss "
        f"{card['final_train_loss']:.4f}; validation accuracy {100 * card['final_validation_accuracy']:.1f}%; run card: {Path(args.out) / 'run_card.json'}"
    )
    print(f"use it: rtgrasp-robot run --objects household.yaml --predictor grconvnet --set predictor.weights={Path(args.out).resolve()}")
    return 0
