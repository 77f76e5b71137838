"""``rtgrasp-robot eval``: a predictor's rectangle-metric accuracy on the dataset's folds, on the
original images and the augmented crops, with constrained and unconstrained decoding."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rtgrasp_robot.cli.numbers import COUNT, Whole
from rtgrasp_robot.cli.options import force_option, model_options, predictor_overrides, threads_option
from rtgrasp_robot.dataset.splits import FOLDS, SPLITS
from rtgrasp_robot.predictors.label import folder_label, method_label
from rtgrasp_robot.workcell.schema import DEFAULT_PREDICTOR

EVALUATIONS = "evaluations"
"""The folder, in the current one, that ``eval``'s prediction files go under by default."""


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``eval`` verb."""
    parser = verbs.add_parser(
        "eval",
        help=f"score a predictor on a fold (or all folds) of the built dataset (default predictor: {DEFAULT_PREDICTOR}; a model with --model)",
        parents=[
            model_options(implies=False, workcell=False),
            force_option("replace prediction files an earlier run wrote"),
            threads_option(),
        ],
    )
    parser.add_argument("--data", type=Path, required=True, metavar="DIR", help="a folder written by `dataset build`")
    parser.add_argument("--split", choices=SPLITS, required=True, help=f"the folds to score: {' or '.join(SPLITS)}")
    folds = parser.add_mutually_exclusive_group(required=True)
    folds.add_argument("--fold", type=Whole(ge=0, le=FOLDS - 1), metavar="K", help=f"the fold to test, 0..{FOLDS - 1}")
    folds.add_argument("--all-folds", action="store_true", help="every fold, with mean and std")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a predictor setting, e.g. --set predictor.max_reasoning_tokens=64",
    )
    parser.add_argument(
        "--sets",
        default="original,augmented",
        metavar="NAMES",
        help="which crops of the fold's images to score: original (one centre crop per image) and/or augmented",
    )
    parser.add_argument(
        "--decodings",
        default="constrained,unconstrained",
        metavar="NAMES",
        help="for a model predictor: constrained and/or unconstrained (an unparseable answer counts as wrong)",
    )
    parser.add_argument("--limit", type=COUNT, metavar="N", help="only the first N samples of each fold")
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help=f"where prediction files go (default: {EVALUATIONS}/<predictor and model>/<dataset folder name>, in the current folder)",
    )
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Run ``eval``."""
    from rtgrasp_robot.config.outputs import check_output_file, check_output_folder
    from rtgrasp_robot.dataset.build import SampleSet
    from rtgrasp_robot.dataset.templates import ALL_VARIANTS
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.evaluation.evaluate import DECODINGS, PAPER_FIGURE, decodings, evaluate_fold, figure_name, table
    from rtgrasp_robot.geometry.calibration_file import load_calibration
    from rtgrasp_robot.robot.model import load_robot
    from rtgrasp_robot.workcell.build_context import build_context
    from rtgrasp_robot.workcell.schema import build_raw, load_workcell

    sets = _names(args.sets, tuple(s.value for s in SampleSet), "--sets")
    wanted = _names(args.decodings, DECODINGS, "--decodings")
    if args.limit is not None and args.limit < 1:
        raise UsageError(f"--limit must be at least 1, got {args.limit}")
    predictor_name, flags = predictor_overrides(args, default=DEFAULT_PREDICTOR)
    config = load_workcell(build_raw(None, flags + args.set, {"predictor": predictor_name}), "<command line>")
    out_dir = check_output_folder(
        args.out or Path(EVALUATIONS) / folder_label(method_label(config.predictor)) / args.data.resolve().name, force=None
    )
    context = build_context(config, load_calibration(config.resolve(config.camera.calibration)), load_robot(config.robot.model))
    predictor = config.predictor.make(context)
    # every variant's fold files hold the same images, instructions and rectangles: read the model's, or one that was built
    variant = next((v for v in (getattr(predictor, "variant", "rt"), *ALL_VARIANTS) if (args.data / v).is_dir()), "rt")
    decoded_predictors = decodings(predictor, wanted)
    folds = range(FOLDS) if args.all_folds else [args.fold]
    runs = [(sample_set, decoding, decoded, k) for sample_set in sets for decoding, decoded in decoded_predictors.items() for k in folds]
    paths = {
        run[:2] + run[3:]: out_dir / f"{predictor.name}-{args.split}-fold{run[3]}-{run[0]}-{run[1].replace(' ', '-')}.jsonl" for run in runs
    }
    for path in paths.values():
        if path.exists():
            check_output_file(path, force=args.force)
    results = [
        evaluate_fold(
            decoded,
            args.data,
            args.split,
            k,
            paths[(sample_set, decoding, k)],
            limit=args.limit,
            progress=sys.stderr.isatty(),
            variant=variant,
            sample_set=SampleSet(sample_set),
            decoding=decoding,
        )
        for sample_set, decoding, decoded, k in runs
    ]
    print(table(predictor.name, results))
    print(f"\nThe paper's Table I matches ({figure_name(*PAPER_FIGURE)}): it splits its augmented samples into folds and decodes freely.")
    print(f"predictions: {out_dir}")
    return 0


def _names(text: str, choices: tuple[str, ...], flag: str) -> tuple[str, ...]:
    """A comma-separated subset of ``choices``.

    Raises:
        UsageError: An unknown or empty list.
    """
    from rtgrasp_robot.errors import UsageError

    names = tuple(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    if not names or any(n not in choices for n in names):
        raise UsageError(f"{flag}: choose from {', '.join(choices)}, comma-separated; got {text!r}")
    return names
