"""``rtgrasp-robot model tiny --out DIR``: build a tiny LLaVA for demos and tests."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``model`` verb."""
    parser = verbs.add_parser("model", help="model utilities")
    actions = parser.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True
    tiny = actions.add_parser(
        "tiny",
        help="build a tiny, randomly initialised LLaVA (with a tokenizer trained here) to try the rtgrasp predictor",
        description="Build a tiny LLaVA-family model in code and save it. Its answers are valid but meaningless; "
        "use it to exercise `run --predictor rtgrasp --model DIR` without real weights.",
    )
    tiny.add_argument("--out", type=Path, required=True, metavar="DIR", help="folder to write")
    tiny.add_argument("--force", action="store_true", help="write over a folder that already holds files")
    tiny.add_argument("--seed", type=int, default=0, help="initialisation seed")
    tiny.set_defaults(handler=handle_tiny)


def handle_tiny(args: argparse.Namespace) -> int:
    """Run ``model tiny``."""
    from rtgrasp_robot.config.outputs import check_output_folder
    from rtgrasp_robot.models.tiny import TinySpec, build_tiny_vlm

    check_output_folder(args.out, force=args.force)
    out = build_tiny_vlm(args.out, TinySpec(seed=args.seed))
    print(f"wrote a tiny LLaVA to {out}; try: rtgrasp-robot run --objects household.yaml --model {out} --limit 3")
    return 0
