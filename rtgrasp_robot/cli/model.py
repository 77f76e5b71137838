"""``rtgrasp-robot model tiny --out DIR``: build a tiny LLaVA for demos, tests and CPU training."""

from __future__ import annotations

import argparse
from dataclasses import fields
from pathlib import Path

from rtgrasp_robot.cli.numbers import COUNT, SEED
from rtgrasp_robot.cli.options import force_option

_SIZES = (
    ("image_size_px", "--image-size", "the vision tower's input [px]; crops are resized to it"),
    ("patch_size_px", "--patch-size", "the vision tower's patch [px]"),
    ("vision_hidden", "--vision-hidden", "vision tower width"),
    ("vision_layers", "--vision-layers", "vision tower layers"),
    ("text_hidden", "--text-hidden", "language model width"),
    ("text_layers", "--text-layers", "language model layers"),
    ("vocab_size", "--vocab-size", "BPE vocabulary size"),
)


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``model`` verb."""
    from rtgrasp_robot.llava.tiny import TinySpec
    from rtgrasp_robot.llava.vision_towers import VISION_TOWERS

    defaults = {f.name: f.default for f in fields(TinySpec)}
    parser = verbs.add_parser("model", help="model utilities")
    actions = parser.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True
    tiny = actions.add_parser(
        "tiny",
        help="build a tiny, randomly initialised LLaVA (with a tokenizer trained here) to try or train the rtgrasp predictor",
        description="Build a tiny LLaVA-family model in code and save it. Untrained, its answers are valid but meaningless; "
        "use it to exercise `run --model DIR` without real weights, or as the base of `train --strategy full` on a CPU "
        "(the sizes and initialisation below; models/README.md has the recipe of the shipped model).",
        parents=[force_option("write over a folder that already holds files")],
    )
    tiny.add_argument("--out", type=Path, required=True, metavar="DIR", help="folder to write")
    tiny.add_argument("--seed", type=SEED, default=0, help="initialisation seed")
    for name, flag, text in _SIZES:
        tiny.add_argument(flag, dest=name, type=COUNT, default=defaults[name], help=f"{text} (default {defaults[name]})")
    tiny.add_argument(
        "--vision-tower",
        choices=VISION_TOWERS,
        default=defaults["vision_tower"],
        help="; ".join(f"{name}: {tower.summary}" for name, tower in VISION_TOWERS.items()) + f" (default {defaults['vision_tower']})",
    )
    tiny.add_argument(
        "--fan-in-init",
        action=argparse.BooleanOptionalAction,
        default=False,
        help="start the language model and projector at std 1/sqrt(fan-in), which a model trained from scratch needs",
    )
    tiny.add_argument(
        "--sincos-positions",
        action=argparse.BooleanOptionalAction,
        default=False,
        help="start the vision tower's patch positions at 2-D sine-cosine values",
    )
    tiny.add_argument(
        "--templates-corpus",
        action="store_true",
        help="train the tokenizer on the reasoning templates too, so `rt` answers take fewer tokens",
    )
    tiny.set_defaults(handler=handle_tiny)

    export = actions.add_parser(
        "export",
        help="copy a training run's whole model, with its run card and checksums, into a model folder",
        description="Make a self-contained model folder from a `train` run (its model/ or merged/ folder), with the run card "
        "and checksums.sha256, so that `run --model DIR` loads it and refuses it if a file goes missing or is damaged.",
        parents=[force_option("replace a non-empty --out")],
    )
    export.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a folder written by `train`")
    export.add_argument("--out", type=Path, required=True, metavar="DIR", help="the model folder to write, e.g. models/NAME")
    export.set_defaults(handler=handle_export)
    _add_estimate(actions)


def _add_estimate(actions: argparse._SubParsersAction) -> None:
    """Register ``model estimate``."""
    from rtgrasp_robot.cli.numbers import POSITIVE
    from rtgrasp_robot.training import estimate as e

    parser = actions.add_parser(
        "estimate",
        help="estimate GPU memory and step time of each training strategy from a model's shapes (not measured)",
        description="Print, for each training strategy (or --strategy), the parameters that train, the GPU memory of weights, "
        "gradients with AdamW's states and activations, and the time of one optimiser step, computed from config.json's shapes "
        "(no weights are read). They are estimates, not measurements: benchmarks/gpu_day.py measures them on a GPU.",
    )
    parser.add_argument(
        "--base",
        type=Path,
        required=True,
        metavar="MODEL_DIR",
        help="a LLaVA model folder (only its config.json is read), or a shipped model's id",
    )
    parser.add_argument(
        "--strategy", choices=("pretrain", "lora", "qlora", "full"), help="one strategy (default: all; qlora is lora with --quantize 4bit)"
    )
    parser.add_argument("--lora-r", type=COUNT, default=64, metavar="R", help="LoRA rank (default 64, the paper's)")
    parser.add_argument(
        "--per-device-batch",
        type=COUNT,
        default=e.PAPER_PER_DEVICE_BATCH,
        metavar="N",
        help=f"samples a forward-backward pass (default {e.PAPER_PER_DEVICE_BATCH}, train's)",
    )
    parser.add_argument(
        "--batch-size",
        type=COUNT,
        default=e.PAPER_BATCH,
        metavar="N",
        help=f"samples an optimiser step (default {e.PAPER_BATCH}, the paper's)",
    )
    parser.add_argument(
        "--prompt-tokens",
        type=COUNT,
        default=e.PROMPT_TOKENS,
        metavar="N",
        help=f"prompt tokens besides the image (default {e.PROMPT_TOKENS})",
    )
    parser.add_argument(
        "--answer-tokens",
        type=COUNT,
        default=e.ANSWER_TOKENS,
        metavar="N",
        help=f"answer tokens, reasoning and pose (default {e.ANSWER_TOKENS})",
    )
    parser.add_argument(
        "--tflops",
        type=POSITIVE,
        default=e.SUSTAINED_TFLOPS,
        metavar="T",
        help=f"the GPU's sustained bf16 TFLOP/s (default {e.SUSTAINED_TFLOPS:g}, about 30%% of an H100's dense peak)",
    )
    parser.set_defaults(handler=handle_estimate)


def handle_estimate(args: argparse.Namespace) -> int:
    """Run ``model estimate``."""
    from transformers import AutoConfig

    from rtgrasp_robot.errors import ModelLoadError
    from rtgrasp_robot.training.estimate import Shapes, estimate, format_table

    base = args.base
    if not base.exists():
        from rtgrasp_robot.config.shipped_models import resolve_model

        base = resolve_model(base, "--base")
    try:
        config = AutoConfig.from_pretrained(base, local_files_only=True)
        shapes = Shapes.from_config(config)
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
        raise ModelLoadError(
            str(base), "--base", f"has no LLaVA config.json the estimate can read ({type(err).__name__}: {str(err).splitlines()[0][:200]})"
        ) from None
    chosen = [args.strategy] if args.strategy else ["pretrain", "lora", "qlora", "full"]
    common = {
        "lora_r": args.lora_r,
        "per_device_batch": args.per_device_batch,
        "batch": args.batch_size,
        "prompt_tokens": args.prompt_tokens,
        "answer_tokens": args.answer_tokens,
        "sustained_tflops": args.tflops,
    }
    estimates = [
        estimate(shapes, "lora" if name == "qlora" else name, quantize="4bit" if name == "qlora" else "none", **common) for name in chosen
    ]
    print(format_table(estimates, str(base), per_device_batch=args.per_device_batch, batch=args.batch_size, sustained_tflops=args.tflops))
    return 0


def handle_tiny(args: argparse.Namespace) -> int:
    """Run ``model tiny``."""
    from rtgrasp_robot.config.outputs import atomic_folder, check_output_folder
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm
    from rtgrasp_robot.llava.vision_towers import vision_tower

    values = {name: getattr(args, name) for name, _, _ in _SIZES}
    _check_sizes(values)
    spec = TinySpec(
        **values, vision_tower=args.vision_tower, fan_in_init=args.fan_in_init, sincos_positions=args.sincos_positions, seed=args.seed
    )
    problem = vision_tower(spec.vision_tower).check(spec)
    if problem:
        raise UsageError(problem)
    check_output_folder(args.out, force=args.force)
    corpus: list[str] = []
    if args.templates_corpus:
        from rtgrasp_robot.dataset.templates import load_templates

        corpus = [t for texts in load_templates().by_category.values() for t in texts]
    from transformers.utils import logging as transformers_logging

    transformers_logging.disable_progress_bar()  # a bar for a one-file save is noise, and would split an error's one line
    with atomic_folder(args.out) as partial:
        build_tiny_vlm(partial, spec, extra_corpus=corpus)
    out = args.out
    print(f"wrote a tiny LLaVA to {out}; try: rtgrasp-robot run --objects household.yaml --model {out} --limit 3")
    return 0


VISION_HEADS = 2
"""Attention heads of the tiny model's vision tower (``build_tiny_vlm``'s CLIP config)."""
SPECIAL_TOKENS = 4
"""Special tokens of the tiny model's byte-level tokenizer: padding, BOS, EOS and the image token."""


def _check_sizes(values: dict[str, int]) -> None:
    """Refuse sizes the tiny model cannot take: widths its attention heads do not divide (rotary
    positions need an even head width), and a vocabulary smaller than the byte alphabet.

    Raises:
        UsageError: Naming the option and the sizes that work.
    """
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.llava.tiny import TinySpec

    text_step = 2 * TinySpec().heads
    if values["vision_hidden"] % VISION_HEADS:
        raise UsageError(f"--vision-hidden must be a multiple of {VISION_HEADS} (its attention heads), got {values['vision_hidden']}")
    if values["text_hidden"] % text_step:
        raise UsageError(
            f"--text-hidden must be a multiple of {text_step} (its {TinySpec().heads} attention heads of even width), got {values['text_hidden']}"
        )
    from tokenizers import pre_tokenizers

    smallest = len(pre_tokenizers.ByteLevel.alphabet()) + SPECIAL_TOKENS
    if values["vocab_size"] < smallest:
        raise UsageError(
            f"--vocab-size must be at least {smallest} (the 256 byte tokens and {SPECIAL_TOKENS} special ones), got {values['vocab_size']}"
        )


def handle_export(args: argparse.Namespace) -> int:
    """Run ``model export``."""
    from rtgrasp_robot.llava.export import export_run

    out = export_run(args.run_dir, args.out, force=args.force)
    print(f"wrote {out} (with run_card.json and checksums.sha256); run it: rtgrasp-robot run --objects household.yaml --model {out}")
    return 0
